"""refine from Python: a simulated drive refined with the mount model, the keyword arguments
being the command line's flags with their defaults, and the GIL released while Ceres works."""

import json
import math
import threading
import time

import pytest

import groundcal
from help_text import flag_defaults, signature_defaults

FIVE = ("yaw", "pitch", "roll", "height", "lateral")


def drive(source, frames=200, seed=7):
    scenario = json.loads((source / "datasets/scenarios/undulating_road.json").read_text())
    scenario["drive"]["frames"] = frames
    scenario["seed"] = seed
    return groundcal.simulate(scenario), scenario["mount"]


def test_the_mount_of_a_simulated_drive_is_found_within_its_sigma(source):
    d, mount = drive(source)
    assert len(d.frames) == 200 and d.frames[0].truth is not None
    r = groundcal.refine(d, model="mount", loss="huber", heading_sigma=1.0, lateral_sigma=0.3)
    assert r.summary.ok == 200 and r.mount_unobservable == []
    for name in FIVE:
        error = getattr(r.mount, name) - mount[name]
        sigma = getattr(r.mount_sigma, name)
        assert 0 < sigma and abs(error) < 4 * sigma, (name, error, sigma)
    # Without the priors, yaw and lateral are held at their seed and have no sigma.
    held = groundcal.refine(d, model="mount", max_iterations=5)
    assert held.mount_unobservable == ["yaw", "lateral"]
    # Not 0 (issue #26): NaN, unknown.
    assert math.isnan(held.mount_sigma.yaw) and math.isnan(held.mount_sigma.lateral)
    assert held.mount_sigma.pitch > 0


def test_per_frame_refinement_from_given_poses(source):
    d, _ = drive(source, frames=20)
    truth = [f.truth for f in d.frames]
    from_truth = groundcal.refine(d, initial=truth)
    from_closed_form = groundcal.refine(d)
    for a, b in zip(from_truth.frames, from_closed_form.frames):
        # Two starts, one minimum (to the solver's tolerances).
        assert a.pose.height == pytest.approx(b.pose.height, abs=1e-5)
    with pytest.raises(groundcal.InputError, match="initial: 3 poses for 20 frames"):
        groundcal.refine(d, initial=truth[:3])


def cli_defaults(cli):
    """refine's flags and their defaults, as `groundcal refine --help` prints them."""
    flags = flag_defaults(cli("refine", "--help").stdout)
    del flags["dataset"], flags["out"]
    del flags["log"], flags["v"]  # every verb's: the messages' prefix, glog's verbosity
    return flags


def same(cli_text, python_text):
    if python_text == "None":
        return cli_text in ("none", "")
    if python_text.startswith("'"):
        return cli_text == python_text.strip("'")
    if python_text in ("True", "False"):
        return cli_text == python_text.lower()
    return float(cli_text) == float(python_text)


def test_the_keyword_arguments_are_the_command_lines_flags_with_its_defaults(cli):
    flags = cli_defaults(cli)
    ours = signature_defaults(groundcal.refine)
    ours.pop("initial"), ours.pop("dataset_name")
    assert sorted(flags) == sorted(ours)
    for name, text in flags.items():
        assert same(text, ours[name]), (name, text, ours[name])
    # calibrate takes the same options (its own defaults: the target's model, a Cauchy loss).
    calibrate = signature_defaults(groundcal.calibrate)
    assert set(flags) <= set(calibrate)
    assert calibrate["model"] == "None" and calibrate["loss"] == "'cauchy'"


def test_options_are_checked_with_the_command_lines_messages(source):
    d, _ = drive(source, frames=5)
    with pytest.raises(groundcal.InputError, match="per_frame"):
        groundcal.refine(d, model="rigid")
    with pytest.raises(groundcal.InputError, match="free_intrinsics: 'k1' is not one of"):
        groundcal.refine(d, free_intrinsics="fx,k1")
    with pytest.raises(groundcal.InputError, match="temporal_sigma: give five numbers"):
        groundcal.refine(d, temporal_sigma=[0.1, 0.1])
    with pytest.raises(groundcal.InputError, match="threads: must be at least 1"):
        groundcal.refine(d, threads=0)
    with pytest.raises(groundcal.InputError, match="heading_sigma: 'wide' is not a number"):
        groundcal.refine(d, model="mount", heading_sigma="wide")
    with pytest.raises(groundcal.InputError, match="estimate_offsets: expected True, False or None"):
        groundcal.refine(d, estimate_offsets="yes")
    with pytest.raises(TypeError):
        groundcal.refine(d, "mount")  # the options are keyword-only
    # Accepted spellings: a list of intrinsics, "none" for no prior.
    r = groundcal.refine(d, model="mount", heading_sigma="none", max_iterations=2)
    assert "yaw" in r.mount_unobservable


def test_the_gil_is_released_while_refine_works(source):
    d, _ = drive(source, frames=1000)
    ticks = []
    done = threading.Event()

    def count():
        while not done.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    counter = threading.Thread(target=count)
    counter.start()
    start = time.perf_counter()
    groundcal.refine(d, model="mount")
    end = time.perf_counter()
    done.set()
    counter.join()
    # A call that held the GIL would stop the counter for its whole length (one tick at most,
    # as it enters); released, the counter ticks every millisecond or so.
    during = [t for t in ticks if start < t < end]
    assert len(during) >= 3, (len(during), end - start)
