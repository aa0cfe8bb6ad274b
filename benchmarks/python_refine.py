#!/usr/bin/env python3
"""refine from Python against the command line on the same 1 000-frame drive (issue #13: within
5 %): the same work both ways, read the dataset, refine, write the result, timed alternately.

  PYTHONPATH=BUILD/python /usr/bin/python3 benchmarks/python_refine.py BUILD/groundcal \
      [--frames 1000] [--repeats 7] [--model mount]

Prints the medians and their ratio, and each side's refine alone (the CLI's from its result's
summary.seconds, Python's from the call). A machine shared with other work is noisy: the ratio of
the medians, measured in one run, is the figure.
"""

import argparse
import json
import pathlib
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

import groundcal

SOURCE = pathlib.Path(__file__).resolve().parents[1]


def startup(cli, runs=5):
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        subprocess.run([cli, "--help"], check=True, capture_output=True)
        times.append(time.perf_counter() - start)
    return times


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("cli")
    parser.add_argument("--frames", type=int, default=1000)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--model", default="mount")
    args = parser.parse_args()

    scenario = json.loads((SOURCE / "datasets/scenarios/undulating_road.json").read_text())
    scenario["drive"]["frames"] = args.frames
    work = pathlib.Path(tempfile.mkdtemp(prefix="groundcal_python_refine."))
    dataset_path = work / "drive.json"
    groundcal.write_dataset(groundcal.simulate(scenario), dataset_path)

    cli_total, cli_refine, py_total, py_refine = [], [], [], []
    for _ in range(args.repeats):
        start = time.perf_counter()
        subprocess.run([args.cli, "refine", "--dataset", str(dataset_path), "--out",
                        str(work / "cli.json"), "--model", args.model],
                       check=True, capture_output=True)
        cli_total.append(time.perf_counter() - start)
        cli_refine.append(groundcal.read_result(work / "cli.json").summary.seconds)

        start = time.perf_counter()
        dataset = groundcal.read_dataset(dataset_path)
        started = time.perf_counter()
        result = groundcal.refine(dataset, model=args.model)
        py_refine.append(time.perf_counter() - started)
        groundcal.write_result(result, work / "py.json")
        py_total.append(time.perf_counter() - start)

    def answer(path):  # the result but for its time and the dataset's name
        r = groundcal.read_result(path)
        r.summary.seconds, r.dataset = 0.0, ""
        return groundcal.result_to_json(r)

    same = answer(work / "cli.json") == answer(work / "py.json")
    m = statistics.median
    print(f"{args.frames} frames, model {args.model}, {args.repeats} runs each (medians):")
    print(f"  read, refine, write: command line {m(cli_total) * 1e3:.1f} ms (the process), "
          f"Python {m(py_total) * 1e3:.1f} ms: ratio {m(py_total) / m(cli_total):.3f}")
    print(f"  refine alone:        command line {m(cli_refine) * 1e3:.1f} ms, "
          f"Python {m(py_refine) * 1e3:.1f} ms: ratio {m(py_refine) / m(cli_refine):.3f}")
    print(f"  the same result to the last bit: {same}")
    print(f"  (the command line's start-up: `groundcal --help` alone, median "
          f"{m(startup(args.cli)) * 1e3:.1f} ms)")
    shutil.rmtree(work)
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
