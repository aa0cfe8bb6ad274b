#!/usr/bin/env python3
"""The online calibrator (groundcal track) over simulated drives: the figures of its issue.

  track_drives.py GROUNDCAL SOURCE_DIR OUT_DIR [SEEDS] [--motion-only] [--motion-seeds N]
                  [-- TRACK_FLAGS...]

For each seed (1..SEEDS, default 20), from datasets/scenarios/undulating_road.json at 20 frames
per second (checkerboard left out):
  - convergence: class C road, 60 s: the time of the first `valid`, and the largest |mount - truth|
    / sigma of every component from then on;
  - re-calibration: the same drive with the mount's pitch stepped by 1 deg at t = 30 s
    (scenario key mount_change): when `recalibrating` is first reported after 30 s, when `valid`
    comes back, and the mount's pitch error then;
  - steadiness: class D road, 1500 frames (75 s), no remount: frames reported `recalibrating`.
And over the range of body motions a robot has (issue #26), 5 classes from the gentlest to the
roughest (pitch 0.05-0.5 deg and roll 0.1-0.6 deg RMS, correlation 0.2-2 s, 0.2-1 px noise,
30-10 frames per second, each linear in the class), N drives each (--motion-seeds, default 8):
  - a 60 s drive with the pitch knocked by +1 deg at t = 30 s: when `recalibrating` is reported,
    when `valid` comes back after it, and the longest run of `valid` frames with a mount
    component more than 3 sigma from the truth;
  - a 1500-frame drive without a knock: frames `recalibrating`, the largest z^2, the longest such
    run.
The body's motion is made by the road (type sinusoids): pitch from terms on both wheel tracks,
roll from opposite terms on the two, each an exponentially correlated motion of the class's RMS
and correlation time (a Lorentzian spectrum), driven at 2 / tau m/s so that the wheelbase's
filter lies above it. Each drive's own pitch RMS is measured from its truth; the knock must be
reported within 2 s where 1 deg is at least 4 sigma of a 2-second mean of that pitch (an
exponentially correlated motion's), within 6 s elsewhere.
Flags after `--` are given to every `groundcal track` (e.g. `-- --detect-seconds 5`).
Writes OUT_DIR/track_drives.md (a table per study and the summary) and prints the summary.
"""
import json
import math
import os
import random
import subprocess
import sys

KEYS = ["yaw", "pitch", "roll", "height", "lateral"]
TRACK_FLAGS = []


def run(cmd):
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def track(groundcal, scenario, out_dir, name, measure=None):
    scenario_path = os.path.join(out_dir, name + ".scenario.json")
    dataset = os.path.join(out_dir, name + ".json")
    result = os.path.join(out_dir, name + ".jsonl")
    with open(scenario_path, "w") as f:
        json.dump(scenario, f)
    run([groundcal, "simulate", "--scenario", scenario_path, "--out", dataset])
    run([groundcal, "track", "--dataset", dataset, "--out", result, "--loss", "huber", "--quiet"] +
        TRACK_FLAGS)
    with open(result) as f:
        lines = [json.loads(line) for line in f]
    if measure is not None:
        with open(dataset) as f:
            measure.update(body_motion(json.load(f), scenario))
    for p in (scenario_path, dataset, result):
        os.remove(p)
    return lines


def truth_of(scenario, t):
    m = {k: scenario["mount"].get(k, 0.0) for k in KEYS}
    change = scenario.get("mount_change")
    if change and t >= change["time"]:
        for k in KEYS:
            m[k] += change.get(k, 0.0)
    return m


WHEELBASE, TRACK = 2.7, 1.6  # undulating_road.json's vehicle


def motion_class(c):
    """Class c (0 the gentlest .. 4 the roughest): body pitch and roll RMS (deg), correlation
    time (s), pixel noise (px), frames per second."""
    t = c / 4.0
    return {"pitch": 0.05 + 0.45 * t, "roll": 0.1 + 0.5 * t, "tau": 0.2 + 1.8 * t,
            "noise": 0.2 + 0.8 * t, "fps": 30.0 - 20.0 * t}


def motion_drive(base, m, frames, seed, knock=None):
    """A drive whose body pitches and rolls as exponentially correlated motions of m's RMS and
    correlation time: a road of sinusoids, random phases, amplitudes from a Lorentzian spectrum
    (periods up to 25 tau: the body's heave stays a few cm), through the wheelbase's and the
    track's filters (sin(pi L / lambda), cos(pi L / lambda) at least 0.3)."""
    rng = random.Random(seed * 7919 + 17)
    tau = m["tau"]
    v = 2.0 / tau
    f_lo, f_hi = 0.04 / tau, 0.8 * v / WHEELBASE
    period = max(200.0, 4.0 * frames / m["fps"])
    df = 1.0 / period
    freqs = [k * df for k in range(1, int(f_hi / df) + 1) if k * df >= f_lo]
    spectrum = [1.0 / (1.0 + (2.0 * math.pi * f * tau) ** 2) for f in freqs]
    total = sum(spectrum)
    terms = []
    for kind in ("pitch", "roll"):
        var = math.radians(m[kind]) ** 2
        for f, p in zip(freqs, spectrum):
            a = math.sqrt(2.0 * var * p / total)  # the angle's amplitude, rad
            wavelength = v / f
            phase = rng.uniform(0.0, 360.0)
            x = math.pi * WHEELBASE / wavelength
            if kind == "pitch":  # both tracks: pitch = (z(x + L) - z(x)) / L
                terms.append({"amplitude": a * WHEELBASE / (2.0 * max(abs(math.sin(x)), 0.3)),
                              "wavelength": wavelength, "phase_deg": phase})
            else:  # z_left = -z_right: roll = 2 z cos(x) / track, averaged over the axles
                b = a * TRACK / (2.0 * max(abs(math.cos(x)), 0.3))
                terms.append({"amplitude": b, "wavelength": wavelength, "phase_deg": phase,
                              "track": "left"})
                terms.append({"amplitude": b, "wavelength": wavelength,
                              "phase_deg": phase + 180.0, "track": "right"})
    s = json.loads(json.dumps(base))
    s["seed"] = seed
    s["road"] = {"type": "sinusoids", "sinusoids": terms}
    s["drive"]["speed"] = v
    s["drive"]["fps"] = m["fps"]
    s["drive"]["frames"] = frames
    # The wander as the base drive's in time (its periods, heading and lateral's slope).
    scale = v / base["drive"]["speed"]
    s["drive"]["lateral_wander"]["wavelength"] *= scale
    s["drive"]["lateral_wander"]["amplitude"] *= scale
    s["drive"]["heading_wander"]["wavelength"] *= scale
    s["observation"]["sigma_px"] = m["noise"]
    if knock:
        s["mount_change"] = knock
    return s


def body_motion(dataset, scenario):
    """The body's pitch RMS (deg) and the camera height's RMS about the mount's (m), from the
    frames' truth (the knock taken out)."""
    out = {}
    frames = [f for f in dataset["frames"] if "truth" in f]
    for key in ("pitch", "roll", "height"):
        x = [f["truth"][key] - truth_of(scenario, f["time"])[key] for f in frames]
        mean = sum(x) / len(x)
        out[key + "_rms"] = math.sqrt(sum((v - mean) ** 2 for v in x) / len(x))
    return out


def mean_sigma(rms, tau, t):
    """The sigma of the mean over t seconds of an exponentially correlated motion."""
    x = tau / t
    return rms * math.sqrt(2.0 * x - 2.0 * x * x * (1.0 - math.exp(-1.0 / x)))


def off_runs(lines, scenario, start=None):
    """The longest run (s) of `valid` frames with a mount component more than 3 sigma from the
    truth (from `start` on), and the component."""
    longest, which, run_start = 0.0, "-", None
    for e in lines:
        if start is not None and e["time"] < start:
            continue
        bad = None
        if e["state"] == "valid" and e.get("mount") and e.get("mount_sigma"):
            truth = truth_of(scenario, e["time"])
            for k in KEYS:
                sigma = e["mount_sigma"][k]
                if sigma and abs(e["mount"][k] - truth[k]) > 3.0 * sigma:
                    bad = k
                    break
        if bad:
            run_start = e["time"] if run_start is None else run_start
            if e["time"] - run_start >= longest:
                longest, which = e["time"] - run_start, bad
        else:
            run_start = None
    return longest, which


def motion_range(groundcal, base, out_dir, seeds):
    md, rows_k, rows_s = [], [], []
    stats = {"detect": 0, "back": 0, "drives": 0, "false": 0, "false_drives": 0, "off": 0,
             "zone2": 0, "zone2_ok": 0, "zone6": 0, "zone6_ok": 0}
    worst_by_class = {}
    for c in range(5):
        m = motion_class(c)
        for seed in range(1, seeds + 1):
            measured = {}
            s = motion_drive(base, m, int(round(60 * m["fps"])), 1000 * c + seed,
                             {"time": 30.0, "pitch": 1.0})
            lines = track(groundcal, s, out_dir, "motion", measured)
            zone = 2.0 if 1.0 >= 4.0 * mean_sigma(measured["pitch_rms"], m["tau"], 2.0) else 6.0
            before = sum(1 for e in lines if e["time"] < 30.0 and e["state"] == "recalibrating")
            recal = next((e for e in lines if e["time"] >= 30.0 and e["state"] == "recalibrating"),
                         None)
            back = None
            if recal is not None:
                back = next((e for e in lines if e["time"] > recal["time"] and
                             e["state"] == "valid"), None)
            d = recal["time"] - 30.0 if recal else None
            v = back["time"] - recal["time"] if back else None
            off, which = off_runs(lines, s, 30.0)
            ok_d = d is not None and d <= zone
            ok_v = v is not None and v <= 10.0
            # Detected: no longer than the detection time plus 2 s; never: 5 s (issue #26).
            ok_off = off <= (d + 2.0 if d is not None else 5.0)
            stats["drives"] += 1
            stats["detect"] += ok_d
            stats["back"] += ok_d and ok_v
            stats["off"] += ok_off
            stats["zone%d" % zone] += 1
            stats["zone%d_ok" % zone] += ok_d and ok_v
            stats["false"] += before
            err = "%.3f ± %.3f" % (back["mount"]["pitch"] - truth_of(s, back["time"])["pitch"],
                                   back["mount_sigma"]["pitch"]) if back else "-"
            rows_k.append("| %d | %d | %.3f | %.3f | %.1f | %d s | %s | %s | %s | %.2f (%s) | %d |" % (
                c + 1, seed, measured["pitch_rms"], measured["roll_rms"],
                1.0 / mean_sigma(measured["pitch_rms"], m["tau"], 2.0), zone,
                "%.2f" % d if d is not None else "never", "%.2f" % v if v is not None else "never",
                err, off, which, before))
            # The same motion without a knock, 1500 frames.
            s = motion_drive(base, m, 1500, 1000 * c + 500 + seed)
            lines = track(groundcal, s, out_dir, "motion_steady", measured)
            n = sum(1 for e in lines if e["state"] == "recalibrating" and
                    "contradict" in e.get("state_reason", ""))
            first = next((e["time"] for e in lines if e["state"] == "valid"), None)
            off, which = off_runs(lines, s)
            z2 = max(e["change_chi2"] for e in lines)
            stats["false"] += n
            stats["false_drives"] += 1 if n else 0
            stats["off"] += off <= 2.0
            worst_by_class[c] = max(worst_by_class.get(c, 0.0), z2)
            rows_s.append("| %d | %d | %.3f | %.3f | %s | %d | %.1f | %.2f (%s) |" % (
                c + 1, seed, measured["pitch_rms"], measured["roll_rms"],
                "%.2f" % first if first is not None else "never", n, z2, off, which))
    md += ["## The motion range: 5 classes, a knock of +1° in pitch at t = 30 s", "",
           "| class | pitch RMS, ° | roll RMS, ° | correlation, s | noise, px | fps |",
           "|---|---|---|---|---|---|"]
    for c in range(5):
        m = motion_class(c)
        md.append("| %d | %.4g | %.4g | %.4g | %.4g | %.4g |" % (
            c + 1, m["pitch"], m["roll"], m["tau"], m["noise"], m["fps"]))
    md += ["", "Per drive: the measured RMS of the body's pitch and roll (the truth's), 1° in "
           "sigmas of a 2-second mean of that pitch, the time allowed for the report (2 s where "
           "that is at least 4, 6 s elsewhere), when `recalibrating` came after the knock, when "
           "`valid` came back after that, the pitch error then, the longest run of `valid` frames "
           "with a component more than 3σ from the truth after the knock, frames "
           "`recalibrating` before it.", "",
           "| class | seed | pitch RMS, ° | roll RMS, ° | 1° / σ(2 s mean) | allowed | "
           "recalibrating after, s | valid again after it, s | pitch error then, ° | "
           "longest valid > 3σ, s | false before |",
           "|---|---|---|---|---|---|---|---|---|---|---|"] + rows_k + [""]
    md += ["## The motion range without a knock: 1500 frames", "",
           "| class | seed | pitch RMS, ° | roll RMS, ° | first valid, s | frames recalibrating | "
           "largest z² | longest valid > 3σ, s |", "|---|---|---|---|---|---|---|---|"] + rows_s + [""]
    n = stats["drives"]
    summary = [
        "motion range: knock reported in the time allowed in %d of %d drives and valid again "
        "within 10 s after it in %d (2 s allowed: %d of %d; 6 s allowed: %d of %d)" % (
            stats["detect"], n, stats["back"], stats["zone2_ok"], stats["zone2"],
            stats["zone6_ok"], stats["zone6"]),
        "motion range: %d frames falsely recalibrating (%d of %d drives without a knock); largest "
        "z² without a knock per class: %s" % (
            stats["false"], stats["false_drives"], n,
            ", ".join("%d: %.1f" % (c + 1, worst_by_class[c]) for c in range(5))),
        "motion range: %d of %d drives never valid more than 3σ off for longer than the "
        "detection time plus 2 s (5 s where never detected; 2 s without a knock)" % (
            stats["off"], 2 * n)]
    return md, summary


def main():
    argv = sys.argv[1:]
    if "--" in argv:
        TRACK_FLAGS.extend(argv[argv.index("--") + 1:])
        argv = argv[:argv.index("--")]
    args = [a for a in argv if not a.startswith("--")]
    motion_only = "--motion-only" in argv
    motion_seeds = 8
    if "--motion-seeds" in argv:
        motion_seeds = int(argv[argv.index("--motion-seeds") + 1])
        args.remove(str(motion_seeds))
    groundcal, source, out_dir = args[0:3]
    seeds = int(args[3]) if len(args) > 3 else 20
    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(source, "datasets/scenarios/undulating_road.json")) as f:
        base = json.load(f)
    base.pop("checkerboard", None)
    motion_md, motion_summary = motion_range(groundcal, base, out_dir, motion_seeds)
    if motion_only:
        with open(os.path.join(out_dir, "track_drives.md"), "w") as f:
            f.write("\n".join(["# groundcal track over the motion range", "",
                               "`benchmarks/track_drives.py --motion-only`, `--loss huber`%s." % (
                                   "".join(" `%s`" % f for f in TRACK_FLAGS)), ""] +
                              motion_md + ["## Summary", ""] +
                              ["- " + s for s in motion_summary] + [""]))
        print("\n".join(motion_summary))
        return
    base["drive"]["fps"] = 20.0
    md = ["# groundcal track over simulated drives", "",
          "`benchmarks/track_drives.py` on `undulating_road.json` at 20 frames per second, "
          "`--loss huber`%s, every other option track's default." % (
              "".join(" `%s`" % f for f in TRACK_FLAGS)), ""]

    # Convergence.
    rows, valid_times, worst_all = [], [], {k: 0.0 for k in KEYS}
    for seed in range(1, seeds + 1):
        s = json.loads(json.dumps(base))
        s["seed"] = seed
        s["drive"]["frames"] = 1200
        lines = track(groundcal, s, out_dir, "converge")
        first = next((i for i, e in enumerate(lines) if e["state"] == "valid"), None)
        worst = {k: 0.0 for k in KEYS}
        if first is not None:
            for e in lines[first:]:
                truth = truth_of(s, e["time"])
                for k in KEYS:
                    sigma = e["mount_sigma"][k]
                    if sigma:
                        worst[k] = max(worst[k], abs(e["mount"][k] - truth[k]) / sigma)
        t = lines[first]["time"] if first is not None else None
        valid_times.append(t)
        for k in KEYS:
            worst_all[k] = max(worst_all[k], worst[k])
        left = sum(1 for e in lines[first or 0:] if e["state"] != "valid") if first is not None else None
        rows.append("| %d | %s | %s | %s |" % (seed, "%.2f" % t if t is not None else "never",
                                                " / ".join("%.2f" % worst[k] for k in KEYS),
                                                left))
    md += ["## Convergence: class C road, 60 s", "",
           "| seed | first valid, s | worst \\|mount − truth\\| / σ after it (yaw / pitch / roll / "
           "height / lateral) | frames not valid after it |", "|---|---|---|---|"] + rows + [""]
    ok_times = [t for t in valid_times if t is not None]
    summary = ["convergence: valid within %s s in %d of %d drives (latest %s s); worst z after "
               "valid: %s" % ("5", sum(1 for t in ok_times if t <= 5.0), seeds,
                              "%.2f" % max(ok_times) if ok_times else "-",
                              ", ".join("%s %.2f" % (k, worst_all[k]) for k in KEYS))]

    # Re-calibration.
    rows, detect_delays, valid_delays = [], [], []
    for seed in range(1, seeds + 1):
        s = json.loads(json.dumps(base))
        s["seed"] = seed
        s["drive"]["frames"] = 1200
        s["mount_change"] = {"time": 30.0, "pitch": 1.0}
        lines = track(groundcal, s, out_dir, "remount")
        before = [e for e in lines if e["time"] < 30.0]
        false_before = sum(1 for e in before if e["state"] == "recalibrating")
        after = [e for e in lines if e["time"] >= 30.0]
        recal = next((e for e in after if e["state"] == "recalibrating"), None)
        back = None
        if recal is not None:
            back = next((e for e in after if e["time"] > recal["time"] and e["state"] == "valid"),
                        None)
        d = recal["time"] - 30.0 if recal else None
        v = back["time"] - 30.0 if back else None
        detect_delays.append(d)
        valid_delays.append(v)
        err = back["mount"]["pitch"] - truth_of(s, back["time"])["pitch"] if back else None
        sig = back["mount_sigma"]["pitch"] if back else None
        rows.append("| %d | %s | %s | %s | %s |" % (
            seed, "%.2f" % d if d is not None else "never", "%.2f" % v if v is not None else "never",
            "%.3f ± %.3f" % (err, sig) if back else "-", false_before))
    md += ["## Re-calibration: pitch +1° at t = 30 s", "",
           "| seed | recalibrating after, s | valid again after, s | pitch error then, deg | "
           "recalibrating before the remount |", "|---|---|---|---|---|"] + rows + [""]
    ok_d = [d for d in detect_delays if d is not None]
    ok_v = [v for v in valid_delays if v is not None]
    summary.append("re-calibration: recalibrating within 2 s in %d of %d drives (latest %s s), valid "
                   "again within 10 s in %d (latest %s s)" % (
                       sum(1 for d in ok_d if d <= 2.0), seeds, "%.2f" % max(ok_d) if ok_d else "-",
                       sum(1 for v in ok_v if v <= 10.0), "%.2f" % max(ok_v) if ok_v else "-"))

    # Steadiness on a class D road.
    rows, false_total, drives_with = [], 0, 0
    for seed in range(1, seeds + 1):
        s = json.loads(json.dumps(base))
        s["seed"] = seed
        s["drive"]["frames"] = 1500
        s["road"]["class"] = "D"
        s["road"]["length"] = 2000.0
        lines = track(groundcal, s, out_dir, "steady")
        n = sum(1 for e in lines if e["state"] == "recalibrating")
        chi2 = max(e["change_chi2"] for e in lines)
        false_total += n
        drives_with += 1 if n else 0
        first = next((e["time"] for e in lines if e["state"] == "valid"), None)
        rows.append("| %d | %d | %.1f | %s |" % (seed, n, chi2,
                                                "%.2f" % first if first is not None else "never"))
    md += ["## Steadiness: class D road, 1500 frames, no remount", "",
           "| seed | frames recalibrating | largest change chi2 per component | first valid, s |",
           "|---|---|---|---|"] + rows + [""]
    summary.append("steadiness: %d of %d class D drives ever recalibrating (%d frames)" % (
        drives_with, seeds, false_total))
    md += motion_md
    summary += motion_summary
    md += ["## Summary", ""] + ["- " + s for s in summary] + [""]
    with open(os.path.join(out_dir, "track_drives.md"), "w") as f:
        f.write("\n".join(md))
    print("\n".join(summary))


if __name__ == "__main__":
    main()
