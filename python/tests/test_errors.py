"""Bad input raises groundcal's exceptions with the command line's messages (JSON paths
included)."""

import numpy as np
import pytest

import groundcal


def test_every_bad_dataset_raises_the_command_lines_message(source, cli, tmp_path):
    bad = sorted((source / "tests/data/bad").glob("*.json"))
    assert len(bad) > 40
    for path in bad:
        done = cli("solve", "--dataset", path, "--out", tmp_path / "r.json", check=False)
        assert done.returncode == 2, path
        message = done.stderr.splitlines()[0]
        prefix = "groundcal solve: "
        assert message.startswith(prefix), message
        with pytest.raises(groundcal.InputError) as raised:
            groundcal.read_dataset(path)
        assert str(raised.value) == message[len(prefix):], path.name


def test_the_exceptions_form_one_family():
    assert issubclass(groundcal.InputError, groundcal.Error)
    assert issubclass(groundcal.DegenerateError, groundcal.Error)
    assert issubclass(groundcal.Error, RuntimeError)
    with pytest.raises(groundcal.Error):
        groundcal.read_dataset("/nonexistent/dataset.json")


def test_a_dataset_built_wrong_is_refused_with_its_path():
    d = groundcal.Dataset()
    d.camera = groundcal.Camera(width=640, height=480, fx=480.0, fy=480.0, cx=320.0, cy=240.0)
    d.line_sets = [groundcal.LineSet(name="a", offsets=[0.0, 1.0])]
    f = groundcal.Frame(id="f")
    f.lines = [groundcal.LineObservation(set="b", index=0, points=[[1.0, 2.0], [3.0, 4.0]])]
    d.frames = [f]
    with pytest.raises(groundcal.InputError, match=r"frames\[0\]\.lines\[0\]\.set"):
        d.check()
    with pytest.raises(groundcal.InputError, match=r"frames\[0\]\.lines\[0\]\.set"):
        groundcal.solve(d)
    with pytest.raises(groundcal.InputError, match="camera.fx"):
        groundcal.Camera(width=640, height=480, fx=-1.0, fy=480.0, cx=320.0, cy=240.0).check()


def test_points_of_the_wrong_shape_are_refused():
    with pytest.raises(groundcal.InputError, match=r"points: expected an array of shape \(N, 2\), "
                       r"got \(3, 3\)"):
        groundcal.LineObservation(set="a", index=0, points=np.zeros((3, 3)))
    line = groundcal.LineObservation(set="a", index=0)
    with pytest.raises(groundcal.InputError, match="points: expected an array of numbers"):
        line.points = [["a", "b"]]
    with pytest.raises(groundcal.InputError, match="ground: expected an array of shape"):
        groundcal.project(groundcal.Camera(), groundcal.GroundPose(), [1.0, 2.0, 3.0])


def test_a_bad_scenario_raises_its_key():
    with pytest.raises(groundcal.InputError, match="scenario"):
        groundcal.simulate({"format": "groundcal-scenario", "version": 1, "seed": -1})


def test_a_message_with_bytes_that_are_not_utf8_is_kept():
    # The parser quotes what it read; a message with those bytes was raised empty.
    with pytest.raises(groundcal.InputError) as raised:
        groundcal.dataset_from_json(b'{"format": "groundcal-dataset", "version": 1, \xff\xfe}',
                                    source="bytes.json")
    message = str(raised.value)
    assert message.startswith("bytes.json: "), message
    assert "\\xff" in message, message


def test_pose_from_matrix_refuses_what_is_not_a_finite_rigid_transform():
    good = groundcal.ground_from_camera(groundcal.GroundPose(yaw=3.0, pitch=-10.0, height=1.2))
    assert groundcal.pose_from_matrix(good).height == pytest.approx(1.2)
    nan = good.copy()
    nan[1, 2] = np.nan
    with pytest.raises(groundcal.InputError,
                       match=r"ground_from_camera\[1\]\[2\]: expected a finite number, got nan"):
        groundcal.pose_from_matrix(nan)
    with pytest.raises(groundcal.InputError, match="ground_from_camera: .* not a rotation"):
        groundcal.pose_from_matrix(np.diag([2.0, 2.0, 2.0, 1.0]))
    with pytest.raises(groundcal.InputError, match="ground_from_camera: .* not a rotation"):
        groundcal.pose_from_matrix(np.diag([1.0, 1.0, -1.0, 1.0]))
    bottom = good.copy()
    bottom[3, 0] = 0.5
    with pytest.raises(groundcal.InputError, match=r"last row is not \(0, 0, 0, 1\)"):
        groundcal.pose_from_matrix(bottom)
    with pytest.raises(groundcal.InputError, match="rvec: expected finite numbers"):
        groundcal.from_opencv([np.nan, 0.0, 0.0], [0.0, 0.0, 1.0])
    with pytest.raises(groundcal.InputError, match="pose.pitch: expected a finite number, got inf"):
        groundcal.ground_from_camera(groundcal.GroundPose(pitch=np.inf, height=1.0))


def test_project_refuses_a_pose_not_above_the_ground():
    camera = groundcal.Camera(width=640, height=480, fx=500.0, fy=500.0, cx=320.0, cy=240.0)
    ground = [[5.0, 0.0]]
    above = groundcal.project(camera, groundcal.GroundPose(pitch=-10.0, height=1.0), ground)
    assert np.isfinite(above).all()
    for height in (-1.0, 0.0):
        with pytest.raises(groundcal.InputError, match="pose.height: the camera has to be above "
                           "the ground"):
            groundcal.project(camera, groundcal.GroundPose(pitch=-10.0, height=height), ground)
    with pytest.raises(groundcal.InputError, match="pose.yaw: expected a finite number, got nan"):
        groundcal.project(camera, groundcal.GroundPose(yaw=np.nan, height=1.0), ground)

