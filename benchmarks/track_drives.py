#!/usr/bin/env python3
"""The online calibrator (groundcal track) over simulated drives: the figures of its issue.

  track_drives.py GROUNDCAL SOURCE_DIR OUT_DIR [SEEDS]

For each seed (1..SEEDS, default 20), from datasets/scenarios/undulating_road.json at 20 frames
per second (checkerboard left out):
  - convergence: class C road, 60 s: the time of the first `valid`, and the largest |mount - truth|
    / sigma of every component from then on;
  - re-calibration: the same drive with the mount's pitch stepped by 1 deg at t = 30 s
    (scenario key mount_change): when `recalibrating` is first reported after 30 s, when `valid`
    comes back, and the mount's pitch error then;
  - steadiness: class D road, 1500 frames (75 s), no remount: frames reported `recalibrating`.
Writes OUT_DIR/track_drives.md (a table per study and the summary) and prints the summary.
"""
import json
import os
import subprocess
import sys

KEYS = ["yaw", "pitch", "roll", "height", "lateral"]


def run(cmd):
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def track(groundcal, scenario, out_dir, name):
    scenario_path = os.path.join(out_dir, name + ".scenario.json")
    dataset = os.path.join(out_dir, name + ".json")
    result = os.path.join(out_dir, name + ".jsonl")
    with open(scenario_path, "w") as f:
        json.dump(scenario, f)
    run([groundcal, "simulate", "--scenario", scenario_path, "--out", dataset])
    run([groundcal, "track", "--dataset", dataset, "--out", result, "--loss", "huber", "--quiet"])
    with open(result) as f:
        lines = [json.loads(line) for line in f]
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


def main():
    groundcal, source, out_dir = sys.argv[1:4]
    seeds = int(sys.argv[4]) if len(sys.argv) > 4 else 20
    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(source, "datasets/scenarios/undulating_road.json")) as f:
        base = json.load(f)
    base.pop("checkerboard", None)
    base["drive"]["fps"] = 20.0
    md = ["# groundcal track over simulated drives", "",
          "`benchmarks/track_drives.py` on `undulating_road.json` at 20 frames per second, "
          "`--loss huber`, every other option track's default.", ""]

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
    md += ["## Summary", ""] + ["- " + s for s in summary] + [""]
    with open(os.path.join(out_dir, "track_drives.md"), "w") as f:
        f.write("\n".join(md))
    print("\n".join(summary))


if __name__ == "__main__":
    main()
