"""worked-example.md from Python: the conventions' numbers, and the closed form and the
refinement giving the command line's numbers to the last bit."""

import numpy as np
import pytest

import groundcal

R_GC = np.array([[0.0159366257, -0.1737674183, 0.984657762],
                 [-0.9998360705, 0.0056947432, 0.0171872652],
                 [-0.0085939598, -0.9847702546, -0.1736481777]])
RVEC = np.array([1.3388749712, -1.3272417686, 1.1038418508])
TVEC = np.array([0.305107197, 0.5891537298, 0.099032727])
GROUND = np.array([[5.0, 1.22], [10.0, 0.0], [20.0, -1.22], [3.0, 0.5]])
PIXELS = np.array([[240.5271466575, 214.042109038], [342.4166491753, 184.569533879],
                   [364.7593566038, 169.7611224005], [296.9530737262, 251.0842207603]])


def camera():
    return groundcal.Camera(width=640, height=480, fx=480.0, fy=480.0, cx=320.0, cy=240.0)


def pose():
    return groundcal.GroundPose(yaw=1.0, pitch=-10.0, roll=0.5, height=0.6, lateral=0.3)


def dataset():
    """The worked example's three lines, seen at 4 to 20 m, with the vanishing point."""
    d = groundcal.Dataset()
    d.camera = camera()
    d.line_sets = [groundcal.LineSet(name="track", offsets=[-1.22, 0.0, 1.22])]
    frame = groundcal.Frame(id="worked", time=0.0)
    along = np.linspace(4.0, 20.0, 5)
    for index, y in enumerate([-1.22, 0.0, 1.22]):
        ground = np.column_stack([along, np.full_like(along, y)])
        points = groundcal.project(d.camera, pose(), ground)
        frame.lines.append(groundcal.LineObservation(set="track", index=index, points=points))
    frame.truth = pose()
    d.frames = [frame]
    return d


def test_the_transform_and_opencv_match_the_worked_example():
    t = groundcal.ground_from_camera(pose())
    np.testing.assert_allclose(t[:3, :3], R_GC, atol=1e-9)
    np.testing.assert_allclose(t[:3, 3], [0.0, 0.3, 0.6], atol=1e-15)
    np.testing.assert_allclose(groundcal.camera_from_ground(pose()) @ t, np.eye(4), atol=1e-15)
    rvec, tvec = groundcal.to_opencv(pose())
    np.testing.assert_allclose(rvec, RVEC, atol=1e-9)
    np.testing.assert_allclose(tvec, TVEC, atol=1e-9)
    back = groundcal.from_opencv(rvec, tvec)
    assert back.yaw == pytest.approx(1.0, abs=1e-12)
    assert back.lateral == pytest.approx(0.3, abs=1e-12)


def test_ground_points_land_on_the_worked_example_pixels():
    np.testing.assert_allclose(groundcal.project(camera(), pose(), GROUND), PIXELS, atol=1e-9)
    # Behind the camera: no pixel.
    assert np.isnan(groundcal.project(camera(), pose(), [[-5.0, 0.0]])).all()


def test_solve_recovers_the_pose():
    result = groundcal.solve(dataset())
    assert result.frames[0].ok, result.frames[0].error
    p = result.frames[0].pose
    for name, value in [("yaw", 1.0), ("pitch", -10.0), ("roll", 0.5), ("height", 0.6),
                        ("lateral", 0.3)]:
        assert getattr(p, name) == pytest.approx(value, abs=1e-9), name


def bits(p):
    return [float(getattr(p, n)).hex() for n in ("yaw", "pitch", "roll", "height", "lateral")]


@pytest.mark.parametrize("verb", ["solve", "refine"])
def test_python_gives_the_command_lines_numbers_to_the_last_bit(tmp_path, cli, verb):
    d = dataset()
    path = tmp_path / "worked.json"
    groundcal.write_dataset(d, path)
    cli(verb, "--dataset", path, "--out", tmp_path / "r.json")
    from_cli = groundcal.read_result(tmp_path / "r.json")
    ours = groundcal.solve(d) if verb == "solve" else groundcal.refine(d)
    assert bits(ours.frames[0].pose) == bits(from_cli.frames[0].pose)
    if verb == "refine":
        assert bits(ours.frames[0].sigma) == bits(from_cli.frames[0].sigma)
