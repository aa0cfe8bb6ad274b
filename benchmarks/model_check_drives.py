#!/usr/bin/env python3
"""The self-check's comparison (include/groundcal/model_check.h) on simulated recordings: each
scenario simulated (its seed replaced by SEED for the undulating road's FIRST..LAST), refined with
the mount model and with the per-frame model (Cauchy loss, one thread, as calibrate's defaults
but the cores), and the residual RMS of each (the root of the mean of the frames' squared rms_px,
as calibrate's check takes it) with their ratio. calibrate refuses a mount above 2x.

    benchmarks/model_check_drives.py CLI SOURCE_DIR [FIRST LAST]   (default seeds 1..5)
"""
import json
import math
import pathlib
import subprocess
import sys
import tempfile


def rms(path):
    frames = json.loads(pathlib.Path(path).read_text())["frames"]
    values = [f["rms_px"] for f in frames if f.get("status") == "ok" and "rms_px" in f]
    return math.sqrt(sum(v * v for v in values) / len(values))


def main():
    cli, source = sys.argv[1], pathlib.Path(sys.argv[2])
    first, last = (int(sys.argv[3]), int(sys.argv[4])) if len(sys.argv) > 4 else (1, 5)
    runs = [("undulating_road", s) for s in range(first, last + 1)]
    runs += [("paper_track", None), ("floor_grid", None)]
    with tempfile.TemporaryDirectory() as work:
        for name, seed in runs:
            scenario = json.loads((source / "datasets/scenarios" / f"{name}.json").read_text())
            if seed is not None:
                scenario["seed"] = seed
            base = pathlib.Path(work) / f"{name}_{seed}"
            base.with_suffix(".scenario.json").write_text(json.dumps(scenario))
            subprocess.run([cli, "simulate", "--scenario", base.with_suffix(".scenario.json"),
                            "--out", base.with_suffix(".json")], check=True, capture_output=True)
            r = {}
            for model in ("mount", "per_frame"):
                out = base.with_suffix(f".{model}.json")
                subprocess.run([cli, "refine", "--dataset", base.with_suffix(".json"), "--out",
                                out, "--model", model, "--loss", "cauchy", "--threads", "1"],
                               check=True, capture_output=True)
                r[model] = rms(out)
            print(f"{name} (seed {scenario['seed']}): mount {r['mount']:.4f} px, per-frame "
                  f"{r['per_frame']:.4f} px, ratio {r['mount'] / r['per_frame']:.3f}", flush=True)


if __name__ == "__main__":
    main()
