"""export from Python: the command line's texts, and a ground point through each exported
transform on groundcal's own pixel."""

import json
import xml.etree.ElementTree as ElementTree

import numpy as np
import pytest
import yaml

import groundcal

GROUND = np.array([[4.0, 1.5], [9.0, -2.0], [25.0, 0.3]])


@pytest.fixture(scope="module")
def refined(source, tmp_path_factory, cli):
    work = tmp_path_factory.mktemp("export")
    dataset = source / "datasets/examples/undulating_road.json"
    cli("refine", "--dataset", dataset, "--model", "mount", "--heading-sigma", "1",
        "--lateral-sigma", "0.3", "--out", work / "r.json")
    return work, dataset, groundcal.read_result(work / "r.json"), groundcal.read_dataset(dataset)


def pixels_through(camera, camera_from_ground):
    """Ground points (X, Y, 0) into the camera by a 4x4 transform, then K and the lens."""
    p = camera_from_ground @ np.column_stack([GROUND, np.zeros(3), np.ones(3)]).T
    ideal = (camera.K @ (p[:3] / p[2])).T[:, :2]
    return groundcal.distort_pixels(camera, ideal)


def rotation_of_quaternion(x, y, z, w):
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def rotation_of_rpy(roll, pitch, yaw):  # URDF: fixed axes, Rz(yaw) Ry(pitch) Rx(roll)
    c, s = np.cos, np.sin
    rz = np.array([[c(yaw), -s(yaw), 0], [s(yaw), c(yaw), 0], [0, 0, 1]])
    ry = np.array([[c(pitch), 0, s(pitch)], [0, 1, 0], [-s(pitch), 0, c(pitch)]])
    rx = np.array([[1, 0, 0], [0, c(roll), -s(roll)], [0, s(roll), c(roll)]])
    return rz @ ry @ rx


def inverse(rotation, translation):
    t = np.eye(4)
    t[:3, :3] = rotation.T
    t[:3, 3] = -rotation.T @ translation
    return t


@pytest.mark.parametrize("fmt", ["ros", "urdf", "opencv", "json"])
def test_each_format_is_the_command_lines_and_lands_on_groundcals_pixel(refined, cli, fmt):
    work, dataset_path, result, dataset = refined
    robot = fmt in ("ros", "urdf")
    base = np.array([-1.2, 0.1, 0.3]) if robot else np.zeros(3)
    extra = ["--base-link", "-1.2,0.1,0.3"] if robot else []
    cli("export", "--result", work / "r.json", "--dataset", dataset_path, "--format", fmt,
        "--out", work / f"out.{fmt}", *extra)
    frames = {"base_link": base} if robot else {}
    ours = groundcal.export(result, fmt, work / f"py.{fmt}", camera_x=dataset.camera_x, **frames)
    # The same text, but for the result's name, which the command line knows as a path.
    theirs = (work / f"out.{fmt}").read_text().replace(str(work / "r.json"), "<result>")
    assert ours == theirs == (work / f"py.{fmt}").read_text()

    if fmt == "json":
        camera_from_ground = np.array(json.loads(ours)["camera_from_ground"])
    elif fmt == "opencv":
        text = ours.split("\n", 1)[1]  # "%YAML:1.0", which PyYAML does not take
        node = yaml.safe_load(text.replace("!!opencv-matrix", ""))["camera_from_ground"]
        camera_from_ground = np.array(node["data"]).reshape(4, 4)
    elif fmt == "ros":
        t = yaml.safe_load(ours)["transform"]
        q = t["rotation"]
        rotation = rotation_of_quaternion(q["x"], q["y"], q["z"], q["w"])
        translation = np.array([t["translation"][k] for k in "xyz"]) + base
        camera_from_ground = inverse(rotation, translation)
    else:
        origin = ElementTree.fromstring(ours).find("joint/origin")
        rotation = rotation_of_rpy(*map(float, origin.get("rpy").split()))
        translation = np.array(list(map(float, origin.get("xyz").split()))) + base
        camera_from_ground = inverse(rotation, translation)
    mount = result.mount
    expected = groundcal.project(dataset.camera, mount, GROUND, default_x=dataset.camera_x)
    got = pixels_through(dataset.camera, camera_from_ground)
    assert np.abs(got - expected).max() < 1e-9


def test_one_frames_pose_and_bad_requests(refined):
    _, _, result, dataset = refined
    frame = result.frames[3]
    text = groundcal.export(result, "json", frame=frame.id, camera_x=dataset.camera_x)
    t = np.array(json.loads(text)["ground_from_camera"])
    np.testing.assert_allclose(
        t, groundcal.ground_from_camera(frame.pose, default_x=dataset.camera_x), atol=1e-15)
    with pytest.raises(groundcal.InputError, match="frame"):
        groundcal.export(result, "json", frame="no-such-frame")
    with pytest.raises(groundcal.InputError, match="format: 'tf' is not one of"):
        groundcal.export(result, "tf")
    with pytest.raises(groundcal.InputError, match="camera_frame"):
        groundcal.export(result, "ros", camera_frame="my camera")
    # As the command line: what a format does not use is refused, not ignored.
    with pytest.raises(groundcal.InputError,
                       match="base_link applies to format ros or urdf, not to opencv"):
        groundcal.export(result, "opencv", base_link=[1.0, 0.0, 0.0])
    with pytest.raises(groundcal.InputError, match="groundcal.camera_info"):
        groundcal.export(result, "camera_info")


def test_camera_info_reads_back_as_the_same_camera(tmp_path, source):
    camera = groundcal.read_camera(source / "tests/data/cameras/left-opencv.yml")
    text = groundcal.camera_info(camera, "left", tmp_path / "left.yaml")
    assert yaml.safe_load(text)["camera_name"] == "left"
    back = groundcal.read_camera(tmp_path / "left.yaml")
    assert (back.width, back.height, back.fx, back.fy, back.cx, back.cy) == \
        (camera.width, camera.height, camera.fx, camera.fy, camera.cx, camera.cy)
    assert back.distortion == camera.distortion + [0.0] * (5 - len(camera.distortion))
