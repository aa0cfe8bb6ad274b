"""detect and calibrate on NumPy images: rendered road frames (PNG, so that Python's decoder
gives OpenCV's pixels) against the command line, and OpenCV's chessboard photographs."""

import math
import pathlib
import pickle
import re
import warnings

import numpy as np
import pytest
from PIL import Image

import groundcal

TARGETS = pathlib.Path(__file__).resolve().parents[2] / "datasets/targets"


def images_of(folder):
    paths = sorted(folder.glob("*.png"))
    return [np.asarray(Image.open(p)) for p in paths], [p.stem for p in paths]


def test_detect_finds_what_the_command_line_finds(rendered_road, cli, tmp_path, source):
    camera = groundcal.read_camera(rendered_road / "camera.json")
    target = groundcal.read_target(source / "datasets/targets/render_road.json")
    images, ids = images_of(rendered_road)
    assert len(images) == 6 and images[0].dtype == np.uint8
    ours = groundcal.detect(images, camera, target, ids=ids)
    cli("detect", "--images", rendered_road, "--camera", rendered_road / "camera.json",
        "--target", source / "datasets/targets/render_road.json", "--out", tmp_path / "d.json",
        "--quiet")
    theirs = groundcal.read_dataset(tmp_path / "d.json")
    assert [f.id for f in ours.frames] == [f.id for f in theirs.frames] == ids
    for a, b in zip(ours.frames, theirs.frames):
        assert a.rejected == b.rejected
        assert [(l.set, l.index) for l in a.lines] == [(l.set, l.index) for l in b.lines]
        for la, lb in zip(a.lines, b.lines):
            np.testing.assert_array_equal(la.points, lb.points)
    # Colour as BGR, and 16 bits, find the same lines.
    colour = np.repeat(images[0][:, :, None], 3, axis=2)
    deep = images[0].astype(np.uint16) * 257
    detector = groundcal.Detector(camera, target)
    one = detector.detect(images[0], ids[0])
    # Arrays whose dtype is not NumPy's own object (unpickled), big-endian, not contiguous.
    unpickled = pickle.loads(pickle.dumps(images[0]))
    big_endian = deep.astype(">u2")
    for other in (colour, deep, np.asfortranarray(images[0]), unpickled, big_endian):
        again = detector.detect(other, ids[0])
        np.testing.assert_array_equal(again.lines[0].points, one.lines[0].points)


def test_bad_images_are_refused(rendered_road, source):
    camera = groundcal.read_camera(rendered_road / "camera.json")
    target = groundcal.read_target(source / "datasets/targets/render_road.json")
    detector = groundcal.Detector(camera, target)
    with pytest.raises(groundcal.InputError, match="dtype is float64, expected uint8 or uint16"):
        detector.detect(np.zeros((720, 1280)))
    with pytest.raises(groundcal.InputError, match="the image is 640x480"):
        detector.detect(np.zeros((480, 640), np.uint8))
    with pytest.raises(groundcal.InputError, match=r"images\[1\]: expected an H x W"):
        groundcal.detect([np.zeros((720, 1280), np.uint8), np.zeros((2, 2, 2, 2), np.uint8)],
                         camera, target)
    with pytest.raises(groundcal.InputError, match="no image given"):
        groundcal.detect([], camera, target)


def calibration_pose(path):
    """calibration.yaml's pose (OpenCV's YAML), by name."""
    block = path.read_text().split("\npose:\n", 1)[1].split("\nsigma:", 1)[0]
    return {k: float(v) for k, v in re.findall(r"^ +(\w+): (\S+)$", block, re.M)}


def test_calibrate_gives_the_command_lines_calibration(rendered_road, source, cli, tmp_path):
    camera = groundcal.read_camera(rendered_road / "camera.json")
    target = groundcal.read_target(source / "datasets/targets/render_road.json")
    images, ids = images_of(rendered_road)
    run = groundcal.calibrate(images, camera, target, ids=ids, threads=1)
    c = run.calibration
    assert c.model == "mount" and c.pose_from == "mount" and len(c.used) == 6
    assert run.refined.summary.ok == 6 and run.closed_form.summary.ok == 6
    assert c.unobservable == ["yaw", "lateral"] and len(run.dataset.frames) == 6
    # The scenario's mount (datasets/scenarios/render_road.json) in what a drive observes (yaw
    # and lateral go with the road's heading and the car's place in the lane).
    for name, value in {"pitch": -6.0, "roll": 0.7, "height": 1.35}.items():
        sigma = getattr(c.sigma, name)
        assert abs(getattr(c.pose, name) - value) < 4 * sigma, (name, sigma)
    # The command line's calibration of the same images, on one core both (Ceres' sums on
    # several run in no fixed order): calibration.yaml's 17 digits give its doubles back.
    cli("calibrate", "--images", rendered_road, "--camera", rendered_road / "camera.json",
        "--target", source / "datasets/targets/render_road.json", "--out", tmp_path / "cal",
        "--quiet", "--pictures-every", "0", "--threads", "1")
    theirs = calibration_pose(tmp_path / "cal/calibration.yaml")
    for name in ("yaw", "pitch", "roll", "height", "lateral"):
        assert getattr(c.pose, name) == theirs[name], name
    assert c.yaml().startswith("%YAML:1.0") and "format: groundcal-calibration" in c.yaml()


def test_a_number_held_at_its_seed_has_no_sigma_and_is_not_exported(rendered_road, source, cli,
                                                                     tmp_path):
    """Issue #26: yaw and lateral of a drive's mount, held at their seed, had sigma 0.0 in Python
    and were exported into a robot's transform as if measured."""
    camera = groundcal.read_camera(rendered_road / "camera.json")
    target = groundcal.read_target(source / "datasets/targets/render_road.json")
    images, ids = images_of(rendered_road)
    run = groundcal.calibrate(images, camera, target, ids=ids, threads=1)
    c = run.calibration
    assert c.unobservable == ["yaw", "lateral"]
    for sigma in (c.sigma, run.refined.mount_sigma):
        assert math.isnan(sigma.yaw) and math.isnan(sigma.lateral)
        assert sigma.pitch > 0 and sigma.roll > 0 and sigma.height > 0
    with pytest.raises(groundcal.InputError,
                       match=r"the mount's yaw and lateral are not observed .*--heading-sigma"
                             r".*give allow_unobserved=True"):
        groundcal.export(run.refined, "urdf")
    assert "unobservable (held at their seed): yaw lateral" in groundcal.export(
        run.refined, "urdf", allow_unobserved=True)
    # The command line: calibrate says what "held at its seed" means, and export --format urdf
    # refuses the held yaw (exit 2) unless --allow-unobserved.
    out = cli("calibrate", "--images", rendered_road, "--camera", rendered_road / "camera.json",
              "--target", source / "datasets/targets/render_road.json", "--out", tmp_path / "cal",
              "--quiet", "--pictures-every", "0", "--threads", "1")
    assert "yaw and lateral are not observed: nothing in these frames tells them apart" in out.stdout
    refused = cli("export", "--result", tmp_path / "cal/refined.json", "--format", "urdf", "--out",
                  tmp_path / "cam.urdf", check=False)
    assert refused.returncode == 2 and "yaw and lateral are not observed" in refused.stderr
    assert not (tmp_path / "cam.urdf").exists()
    cli("export", "--result", tmp_path / "cal/refined.json", "--format", "urdf", "--out",
        tmp_path / "cam.urdf", "--allow-unobserved")
    assert "unobservable (held at their seed): yaw lateral" in (tmp_path / "cam.urdf").read_text()
    yaml_text = (tmp_path / "cal/calibration.yaml").read_text()
    assert re.search(r"^   yaw: \.Nan$", yaml_text, re.M), yaml_text


CHESSBOARD = pathlib.Path("/usr/share/doc/opencv-doc/examples/data")


@pytest.mark.skipif(not (CHESSBOARD / "left01.jpg").exists(),
                    reason="opencv-doc's chessboard photographs are not installed")
def test_detect_on_opencvs_chessboard_photographs(source, cli, tmp_path):
    camera = groundcal.read_camera(CHESSBOARD / "left_intrinsics.yml")
    target = groundcal.read_target(source / "tests/data/targets/opencv-left-chessboard.json")
    paths = [CHESSBOARD / f"left0{k}.jpg" for k in range(1, 10)]
    images = [np.asarray(Image.open(p).convert("L")) for p in paths]
    ours = groundcal.detect(images, camera, target, ids=[p.stem for p in paths])
    found = [f for f in ours.frames if not f.rejected]
    assert len(found) >= 5
    for f in found:
        assert sum(len(l.points) for l in f.lines) > 0


def test_an_image_of_two_channels_is_named_so(source):
    camera = groundcal.Camera(width=64, height=48, fx=50.0, fy=50.0, cx=32.0, cy=24.0)
    target = groundcal.read_target(source / "datasets/targets/render_road.json")
    detector = groundcal.Detector(camera, target)
    with pytest.raises(groundcal.InputError, match=r"\(C = 1, 3 or 4\), got 2 channels"):
        detector.detect(np.zeros((48, 64, 2), np.uint8))
    with pytest.raises(groundcal.InputError, match="got 4 dimensions"):
        detector.detect(np.zeros((48, 64, 3, 1), np.uint8))


@pytest.mark.skipif(not (CHESSBOARD / "left01.jpg").exists(),
                    reason="opencv-doc's chessboard photographs are not installed")
def test_calibrate_checks_its_answer_on_photographs_taken_by_hand(source):
    camera = groundcal.read_camera(CHESSBOARD / "left_intrinsics.yml")
    target = groundcal.read_target(source / "tests/data/targets/opencv-left-chessboard.json")
    paths = [CHESSBOARD / f"left0{k}.jpg" for k in range(1, 10)]
    images = [np.asarray(Image.open(p).convert("L")) for p in paths]
    ids = [p.stem for p in paths]
    # The defaults: a chessboard is held by hand, so the per-frame model, said; it fits.
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        run = groundcal.calibrate(images, camera, target, ids=ids, threads=1)
    c = run.calibration
    assert c.model == "per_frame" and "chessboard" in c.model_choice
    assert c.checked and c.problem == "" and c.per_frame_rms_px is None
    # The mount model, asked for: not an answer, in words, as a warning.
    with pytest.warns(UserWarning, match="the frames do not share one mount: residual .* px "
                      r"against .* px per frame; for photographs taken by hand use "
                      r"model='per_frame'"):
        run = groundcal.calibrate(images, camera, target, ids=ids, threads=1, model="mount")
    c = run.calibration
    assert c.model == "mount" and c.model_choice == ""
    assert c.problem.startswith("the frames do not share one mount")
    assert c.rms_px > 3 * c.per_frame_rms_px
    assert "model_fits: 0" in c.yaml()
