"""Every format read and written from Python: datasets, results, targets, cameras, scenarios,
the files and their JSON texts, byte for byte what the command line writes."""

import copy
import pickle

import numpy as np
import pytest

import groundcal


def test_a_dataset_round_trips_byte_for_byte(source, tmp_path):
    for name in ["paper_track", "floor_grid", "undulating_road"]:
        path = source / "datasets/examples" / f"{name}.json"
        d = groundcal.read_dataset(path)
        groundcal.write_dataset(d, tmp_path / "d.json")
        again = groundcal.read_dataset(tmp_path / "d.json")
        assert groundcal.dataset_to_json(again) == groundcal.dataset_to_json(d)
        text = groundcal.dataset_to_json(d)
        assert groundcal.dataset_to_json(groundcal.dataset_from_json(text)) == text
        assert (tmp_path / "d.json").read_text() == text


def test_the_dataset_is_the_objects_own(source):
    d = groundcal.read_dataset(source / "datasets/examples/paper_track.json")
    d.frames[0].id = "renamed"
    d.frames[0].lines[0].points = np.array([[1.0, 2.0], [3.0, 4.0]])
    d.line_sets[0].offset_sigma = 0.01
    d.frames[0].truth.height = 0.7
    text = groundcal.dataset_to_json(d)
    assert '"id": "renamed"' in text
    back = groundcal.dataset_from_json(text)
    assert back.frames[0].id == "renamed"
    np.testing.assert_array_equal(back.frames[0].lines[0].points, [[1.0, 2.0], [3.0, 4.0]])
    assert back.line_sets[0].offset_sigma == 0.01
    assert back.frames[0].truth.height == 0.7
    assert len(back.frames) == len(d.frames) == 50
    # Points are NumPy arrays of shape (N, 2), float64.
    points = back.frames[1].lines[0].points
    assert points.dtype == np.float64 and points.ndim == 2 and points.shape[1] == 2


def test_a_dataset_built_in_python_is_checked_and_written(tmp_path):
    d = groundcal.Dataset()
    d.camera = groundcal.Camera(width=640, height=480, fx=500.0, fy=500.0, cx=320.0, cy=240.0,
                                distortion=[-0.1, 0.01, 0.0, 0.0])
    d.line_sets = [groundcal.LineSet(name="lanes", offsets=[-1.0, 0.0, 1.5], offset_sigma=0.01)]
    f = groundcal.Frame(id="a", time=0.5)
    f.lines = [groundcal.LineObservation(set="lanes", index=i,
                                         points=[[100.0 + 50 * i, 400.0], [300.0, 200.0 + i]])
               for i in range(3)]
    f.vanishing_points = [groundcal.VanishingPointObservation(set="lanes", point=[320.0, 150.0])]
    f.ground_points = [groundcal.GroundPointObservation(ground=[3.0, 0.5], pixel=[300.0, 350.0])]
    f.lateral = 0.25
    d.frames = [f]
    d.check()
    groundcal.write_dataset(d, tmp_path / "built.json")
    back = groundcal.read_dataset(tmp_path / "built.json")
    assert groundcal.dataset_to_json(back) == groundcal.dataset_to_json(d)
    assert back.camera.distortion == [-0.1, 0.01, 0.0, 0.0]
    np.testing.assert_array_equal(back.frames[0].vanishing_points[0].point, [320.0, 150.0])
    assert back.frames[0].lateral == 0.25
    assert back.find_line_set("lanes").offsets == [-1.0, 0.0, 1.5]
    assert back.find_line_set("nope") is None


def test_a_result_round_trips_byte_for_byte(source, tmp_path, cli):
    path = source / "datasets/examples/undulating_road.json"
    cli("refine", "--dataset", path, "--out", tmp_path / "r.json", "--model", "mount")
    r = groundcal.read_result(tmp_path / "r.json")
    assert r.method == "refined" and r.mount is not None and r.summary.ok == r.summary.frames
    assert r.mount_unobservable == ["yaw", "lateral"]
    groundcal.write_result(r, tmp_path / "again.json")
    assert (tmp_path / "again.json").read_text() == (tmp_path / "r.json").read_text()
    assert groundcal.result_to_json(groundcal.result_from_json(
        groundcal.result_to_json(r))) == groundcal.result_to_json(r)


def test_targets_and_scenarios_read_and_targets_round_trip(source, tmp_path):
    for path in sorted((source / "datasets/targets").glob("*.json")):
        t = groundcal.read_target(path)
        groundcal.write_target(t, tmp_path / "t.json")
        assert groundcal.target_to_json(groundcal.read_target(tmp_path / "t.json")) == \
            groundcal.target_to_json(t)
    board = groundcal.read_target(source / "datasets/targets/render_board.json")
    assert board.is_chessboard and len(board.line_sets) == 2
    s = groundcal.read_scenario(source / "datasets/scenarios/paper_track.json")
    assert s.camera.fx == 480.0 and s.frames == 50


def test_camera_files_of_every_kind_read_the_same_camera(source):
    folder = source / "tests/data/cameras"
    cameras = {p.name: groundcal.read_camera(p) for p in
               [folder / "left-opencv.yml", folder / "left-ros.yaml", folder / "left-camera.json",
                folder / "left-camera-json.yml"]}
    first = next(iter(cameras.values()))
    for name, c in cameras.items():
        assert (c.width, c.height, c.fx, c.fy, c.cx, c.cy, c.distortion) == \
            (first.width, first.height, first.fx, first.fy, first.cx, first.cy,
             first.distortion), name
    np.testing.assert_array_equal(first.K, [[first.fx, 0, first.cx], [0, first.fy, first.cy],
                                            [0, 0, 1]])
    assert len(groundcal.read_camera(folder / "rational-ros.yaml").distortion) == 8


def test_an_element_copied_outlives_its_list(source):
    d = groundcal.read_dataset(source / "datasets/examples/paper_track.json")
    kept = copy.copy(d.frames[0])
    whole = copy.deepcopy(d)
    d.frames.clear()
    assert kept.id == "000000" and len(kept.lines) == 3 and len(d.frames) == 0
    assert len(whole.frames) == 50
    r = groundcal.solve(whole)
    assert copy.copy(r).frames[0].pose == r.frames[0].pose


def test_poses_compare_copy_and_pickle():
    p = groundcal.GroundPose(yaw=1.0, pitch=-2.0, roll=0.5, height=1.2, lateral=0.1, x=1.5)
    assert copy.copy(p) == p and copy.deepcopy(p) == p
    assert pickle.loads(pickle.dumps(p)) == p
    assert repr(p) == "GroundPose(yaw=1.0, pitch=-2.0, roll=0.5, height=1.2, lateral=0.1, x=1.5)"
    q = copy.copy(p)
    q.x = None
    assert q != p and q.x is None
    assert groundcal.pose_from_matrix(groundcal.ground_from_camera(p), with_x=True).yaw == \
        pytest.approx(1.0, abs=1e-12)
