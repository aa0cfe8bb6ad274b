"""The online calibrator from Python: groundcal track's estimates, line for line, and its
flags' defaults."""

import json

import pytest

import groundcal
from help_text import flag_defaults, signature_defaults


def without_latency(line):
    estimate = json.loads(line)
    estimate.pop("latency_ms")
    return estimate


def test_the_estimates_are_track_s(source, cli, tmp_path):
    path = source / "datasets/examples/undulating_road.json"
    cli("track", "--dataset", path, "--out", tmp_path / "t.jsonl")
    theirs = (tmp_path / "t.jsonl").read_text().splitlines()
    dataset = groundcal.read_dataset(path)
    calibrator = groundcal.OnlineCalibrator(dataset)
    ours = [calibrator.update(frame) for frame in dataset.frames]
    assert len(ours) == len(theirs) == 300
    for a, b in zip(ours, theirs):
        assert without_latency(a.json()) == without_latency(b)
    last = ours[-1]
    assert last.state == "valid" and last.progress == 100 and last.unobservable == []
    assert last.mount.height == pytest.approx(1.3, abs=4 * last.mount_sigma.height)


def test_the_keyword_arguments_are_track_s_flags(cli):
    text = cli("track", "--help").stdout
    flags = flag_defaults(text)
    ours = signature_defaults(groundcal.OnlineCalibrator.__init__)
    for name in ["window", "min_frames", "correlation_time", "confirm_frames", "change_frames",
                 "change_threshold", "change_confirm", "memory", "change_calibration",
                 "detect_seconds", "loss_scale", "pixel_sigma",
                 "body_pitch_sigma", "body_roll_sigma", "body_heave_sigma", "threads"]:
        assert float(flags[name]) == float(ours[name]), name
    assert [float(v) for v in flags["target_sigma"].split(",")] == \
        [float(v) for v in ours["target_sigma"].strip("[]").split(",")]
    assert ours["process_noise"] == "None"  # track's empty --process-noise: from the drive
    # track's own defaults of the flags it shares with refine.
    assert float(flags["heading_sigma"]) == float(ours["heading_sigma"]) == 1.0
    assert float(flags["lateral_sigma"]) == float(ours["lateral_sigma"]) == 0.3
    assert int(flags["max_iterations"]) == int(ours["max_iterations"]) == 1


def test_bad_options_and_limits(source):
    dataset = groundcal.read_dataset(source / "datasets/examples/undulating_road.json")
    with pytest.raises(groundcal.InputError, match="window"):
        groundcal.OnlineCalibrator(dataset, window=1)
    with pytest.raises(groundcal.InputError, match="limits: 'tilt' is not one of"):
        groundcal.OnlineCalibrator(dataset, limits={"tilt": (0, 1)})
    with pytest.raises(groundcal.InputError, match=r"limits: 'pitch': expected \(min, max\)"):
        groundcal.OnlineCalibrator(dataset, limits={"pitch": "low"})
    calibrator = groundcal.OnlineCalibrator(dataset, limits={"height": (2.0, 3.0)},
                                            confirm_frames=1)
    states = [calibrator.update(frame).state for frame in dataset.frames]
    assert states[-1] == "invalid"
