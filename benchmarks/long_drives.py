#!/usr/bin/env python3
"""Long drives (issue #14): every verb on the undulating_road scenario stretched to 10^3 .. 10^6
frames (its road made long enough, 10 m/s at 30 fps), each run as its own process under
/usr/bin/time: wall time and peak memory (maximum resident set), and the growth exponent fitted
between 10^4 frames and the largest size measured (log-log least squares).

  benchmarks/long_drives.py BUILD/groundcal OUT [--sizes 1000,10000,100000,1000000]
      [--verbs simulate,solve,refine_per_frame,...]

Writes OUT/long_drives.csv, OUT/long_drives.md and OUT/long_drives.png (matplotlib). The datasets
are made in OUT/work and removed at the end (a 10^6-frame drive is about 1.2 GB).
"""

import argparse
import csv
import json
import math
import pathlib
import shutil
import subprocess
import sys

SOURCE = pathlib.Path(__file__).resolve().parents[1]

# Each verb's command line on a dataset D, writing into folder W.
VERBS = {
    "simulate": lambda d, w: ["simulate", "--scenario", w / "scenario.json", "--out", d],
    "solve": lambda d, w: ["solve", "--dataset", d, "--out", w / "solve.json"],
    "refine_per_frame": lambda d, w: ["refine", "--dataset", d, "--out", w / "r.json"],
    "refine_per_frame_nocov": lambda d, w: ["refine", "--dataset", d, "--out", w / "r.json",
                                            "--covariance=false"],
    "refine_mount": lambda d, w: ["refine", "--dataset", d, "--out", w / "r.json", "--model",
                                  "mount"],
    "refine_mount_nocov": lambda d, w: ["refine", "--dataset", d, "--out", w / "r.json",
                                        "--model", "mount", "--covariance=false"],
    "track": lambda d, w: ["track", "--dataset", d, "--out", w / "track.jsonl"],
}


def scenario(frames):
    s = json.loads((SOURCE / "datasets/scenarios/undulating_road.json").read_text())
    s["drive"]["frames"] = frames
    speed, fps = s["drive"]["speed"], s["drive"]["fps"]
    # The road's period at least the drive (and the car's length) long: it does not repeat.
    s["road"]["length"] = max(s["road"]["length"], math.ceil(speed * frames / fps) + 100.0)
    s.pop("checkerboard", None)  # the OpenCV session at rest is not part of a drive
    return s


def run(cli, args):
    """Wall seconds and peak resident MB of one command, by GNU time."""
    done = subprocess.run(["/usr/bin/time", "-f", "%e %M", cli, *map(str, args)],
                          capture_output=True, text=True)
    if done.returncode not in (0, 1):
        raise SystemExit(f"groundcal {' '.join(map(str, args))}: exit {done.returncode}\n"
                         f"{done.stderr[-2000:]}")
    seconds, kb = done.stderr.strip().splitlines()[-1].split()
    return float(seconds), float(kb) / 1024.0


def exponent(points):
    """The least-squares slope of log(time) against log(frames)."""
    xs = [math.log(n) for n, _ in points]
    ys = [math.log(max(t, 1e-3)) for _, t in points]
    mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sum((x - mx) ** 2 for x in xs)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("cli")
    parser.add_argument("out", type=pathlib.Path)
    parser.add_argument("--sizes", default="1000,10000,100000,1000000")
    parser.add_argument("--verbs", default=",".join(VERBS))
    args = parser.parse_args()
    sizes = [int(s) for s in args.sizes.split(",")]
    verbs = args.verbs.split(",")
    work = args.out / "work"
    work.mkdir(parents=True, exist_ok=True)

    rows = []
    for n in sizes:
        (work / "scenario.json").write_text(json.dumps(scenario(n)))
        dataset = work / "drive.json"
        for verb in ["simulate"] + [v for v in verbs if v != "simulate"]:
            seconds, mb = run(args.cli, VERBS[verb](dataset, work))
            if verb in verbs:
                rows.append({"verb": verb, "frames": n, "seconds": seconds, "peak_mb": mb,
                             "dataset_mb": dataset.stat().st_size / 2**20})
                print(f"{verb:24s} {n:>8d} frames: {seconds:8.2f} s, {mb:8.1f} MB", flush=True)
    shutil.rmtree(work)

    with open(args.out / "long_drives.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)

    lines = ["| verb | " + " | ".join(f"{n:,} frames" for n in sizes) +
             " | exponent (10⁴ on) |", "|---" * (len(sizes) + 2) + "|"]
    for verb in verbs:
        mine = [r for r in rows if r["verb"] == verb]
        cells = [f"{r['seconds']:.2f} s, {r['peak_mb']:.0f} MB" for r in mine]
        fit = [(r["frames"], r["seconds"]) for r in mine if r["frames"] >= 10000]
        slope = f"{exponent(fit):.2f}" if len(fit) >= 2 else "—"
        lines.append(f"| `{verb}` | " + " | ".join(cells) + f" | {slope} |")
    sizes_mb = {r["frames"]: r["dataset_mb"] for r in rows}
    lines.append("")
    lines.append("Dataset sizes: " + ", ".join(f"{n:,} frames {mb:.0f} MB"
                                               for n, mb in sizes_mb.items()) + ".")
    (args.out / "long_drives.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))

    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib missing: no plot", file=sys.stderr)
        return 0
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.2))
    for verb in verbs:
        mine = [r for r in rows if r["verb"] == verb]
        left.loglog([r["frames"] for r in mine], [r["seconds"] for r in mine], "o-", label=verb)
        right.loglog([r["frames"] for r in mine], [r["peak_mb"] for r in mine], "o-", label=verb)
    n = [sizes[0], sizes[-1]]
    t0 = min(r["seconds"] for r in rows if r["frames"] == sizes[0])
    left.loglog(n, [max(t0, 1e-2), max(t0, 1e-2) * sizes[-1] / sizes[0]], "k--", lw=0.8,
                label="linear")
    left.set(xlabel="frames", ylabel="wall time, s", title="time")
    right.set(xlabel="frames", ylabel="peak resident memory, MB", title="memory")
    for ax in (left, right):
        ax.grid(True, which="both", alpha=0.3)
    left.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(args.out / "long_drives.png", dpi=110)
    return 0


if __name__ == "__main__":
    sys.exit(main())
