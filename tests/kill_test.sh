#!/usr/bin/env bash
# No data lost when a run is killed: `solve` writing over an existing good result and `compare`
# writing over an existing good folder are killed (SIGKILL) at random moments, and after each kill
# the destination must be the old complete file or a new complete one (compare: every file of the
# folder, each old or new), with no other visible file. A third of the kills land at a moment
# uniform over the run's time, a third within 5 ms of the moment the destination changes in a
# complete run, a third the moment the destination is seen to change (polled: when the write
# lands, however the writer does it). The hidden temporaries a kill can leave (output_file.h)
# must be gone after the next complete run.
#
# GROUNDCAL_KILL_RUNS (default 6) kills per verb; GROUNDCAL_KILL_SEED the random seed. The
# closing note's figure: GROUNDCAL_KILL_RUNS=200 bash tests/kill_test.sh build/groundcal . build
# Arguments: <groundcal cli> <source dir> <build dir>.
set -euo pipefail
cli=$1
src=$2
# shellcheck source=../tests/shell_check.sh
source "$src/tests/shell_check.sh"
runs=${GROUNDCAL_KILL_RUNS:-6}
seed=${GROUNDCAL_KILL_SEED:-$RANDOM}
if ! command -v python3 >/dev/null; then
  echo "kill_test needs python3"
  exit 1
fi

# Two datasets of the paper's track: the old result comes from the one, the killed runs solve
# the other. Frames enough that a solve takes a few tenths of a second and writes 0.3 MB.
scenario() {  # $1 frames, $2 seed
  sed -e "s/\"frames\": 50/\"frames\": $1/" -e "s/\"seed\": 2024/\"seed\": $2/" \
    -e 's/"points_per_line": 20/"points_per_line": 5/' "$src/datasets/scenarios/paper_track.json"
}
scenario 1200 1 >"$work/s_old.json"
scenario 1200 2 >"$work/s_new.json"
scenario 50 3 >"$work/c_old.json"
scenario 50 4 >"$work/c_new.json"
for s in s_old s_new c_old c_new; do
  "$cli" simulate --scenario "$work/$s.json" --out "$work/$s.dataset.json" 2>/dev/null
done

set +e
python3 - "$cli" "$work" "$runs" "$seed" <<'PY'
import os, random, shutil, signal, subprocess, sys, time

cli, work, runs, seed = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
rng = random.Random(seed)
print(f"kill_test: {runs} kills per verb, seed {seed}")

def normal(data):  # a result without its run time, which differs from run to run
    return b"\n".join(l for l in data.split(b"\n") if b'"seconds"' not in l)

def snapshot(path):  # {name: bytes} of a file, or of each file of a folder
    if os.path.isdir(path):
        return {n: open(os.path.join(path, n), "rb").read() for n in os.listdir(path)
                if not n.startswith(".")}
    return {"": open(path, "rb").read()} if os.path.exists(path) else {}

def hidden(path):  # temporaries that output_file.h's writers leave when killed
    folder = path if os.path.isdir(path) else os.path.dirname(path)
    names = [n for n in os.listdir(folder) if ".tmp-" in n]
    if os.path.isdir(path):
        names += [n for n in os.listdir(os.path.dirname(path)) if ".tmp-" in n]
    return names

def state(path):  # what tells that the destination changed: its visible files
    if os.path.isdir(path):
        paths = [os.path.join(path, n) for n in sorted(os.listdir(path)) if not n.startswith(".")]
    else:
        paths = [path]
    out = []
    for p in paths:
        try:
            st = os.stat(p)
            out.append((p, st.st_ino, st.st_size, st.st_mtime_ns))
        except FileNotFoundError:
            out.append((p, None))
    return out

def restore(old, path):
    if os.path.isdir(old):
        shutil.rmtree(path, ignore_errors=True)
        shutil.copytree(old, path)
    else:
        shutil.copyfile(old, path)

def measure(args, old, path):
    """Run times and the moment the destination changes, over three complete runs."""
    totals, changes = [], []
    for _ in range(3):
        restore(old, path)
        before = state(path)
        start = time.monotonic()
        p = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        changed = None
        while p.poll() is None:
            if changed is None and state(path) != before:
                changed = time.monotonic() - start
        totals.append(time.monotonic() - start)
        if changed is None:
            changed = totals[-1]
        changes.append(changed)
    return sorted(totals)[1], sorted(changes)[1]

def trial(name, args, old, path):
    """Kills `runs` runs; returns the failure count."""
    restore(old, path)
    subprocess.run(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    new = {n: normal(d) for n, d in snapshot(path).items()}
    old_files = snapshot(old)
    total, change = measure(args, old, path)
    print(f"{name}: a run takes {total * 1e3:.0f} ms, the destination changes at "
          f"{change * 1e3:.0f} ms")
    counts = {"old": 0, "new": 0, "empty": 0, "partial": 0, "missing": 0}
    mixed = stray = 0
    modes = ["uniform", "near the change", "at the change"]
    bad_by_mode = {m: 0 for m in modes}
    for i in range(runs):
        restore(old, path)
        before = state(path)
        p = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        if i % 3 == 0:
            delay = rng.uniform(0.0, total)
            time.sleep(delay)
        elif i % 3 == 1:
            delay = max(0.0, change + rng.uniform(-0.005, 0.005))
            time.sleep(delay)
        else:  # the first moment the destination is seen to change
            start = time.monotonic()
            while p.poll() is None and state(path) == before:
                pass
            delay = time.monotonic() - start
        p.send_signal(signal.SIGKILL)
        p.wait()
        now = snapshot(path)
        kinds = set()
        for n in set(old_files) | set(new):
            data = now.get(n)
            if data is None:
                kind = "missing"
            elif n in old_files and data == old_files[n]:
                kind = "old"
            elif normal(data) == new.get(n):
                kind = "new"
            elif not data:
                kind = "empty"
            else:
                kind = "partial"
            counts[kind] += 1
            kinds.add(kind)
        extra = [n for n in now if n not in old_files and n not in new]
        stray += len(extra)
        if "old" in kinds and "new" in kinds:
            mixed += 1
        if kinds - {"old", "new"} or extra:
            bad_by_mode[modes[i % 3]] += 1
            print(f"  kill {i} ({modes[i % 3]}) at {delay * 1e3:.1f} ms: {sorted(kinds)}"
                  + (f", stray {extra}" if extra else ""))
    left = hidden(path)
    subprocess.run(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    after = hidden(path)
    files = "files" if os.path.isdir(old) else "kills"
    print(f"{name}: {runs} kills: " + ", ".join(f"{k} {v}" for k, v in counts.items())
          + f" ({files}); kills leaving old and new files mixed {mixed}; stray visible files "
          f"{stray}; hidden temporaries after the last kill {len(left)}, after the next "
          f"complete run {len(after)}")
    print(f"{name}: kills that left something else than old or new files, by moment: "
          + ", ".join(f"{m} {bad_by_mode[m]} of {len(range(k, runs, 3))}"
                      for k, m in enumerate(modes)))
    bad = counts["empty"] + counts["partial"] + counts["missing"]
    return bad + stray + len(after)

failures = 0
solve_old = os.path.join(work, "old_result.json")
subprocess.run([cli, "solve", "--dataset", os.path.join(work, "s_old.dataset.json"),
                "--out", solve_old], check=True, stderr=subprocess.DEVNULL)
result = os.path.join(work, "result.json")
failures += trial("solve", [cli, "solve", "--dataset", os.path.join(work, "s_new.dataset.json"),
                            "--out", result], solve_old, result)
compare_old = os.path.join(work, "old_cmp")
subprocess.run([cli, "compare", "--dataset", os.path.join(work, "c_old.dataset.json"),
                "--out", compare_old], check=True, stdout=subprocess.DEVNULL,
               stderr=subprocess.DEVNULL)
folder = os.path.join(work, "cmp")
failures += trial("compare", [cli, "compare", "--dataset",
                              os.path.join(work, "c_new.dataset.json"), "--out", folder],
                  compare_old, folder)
sys.exit(1 if failures else 0)
PY
code=$?
set -e
check "every destination old or new after each kill, no stray file" '[ $code -eq 0 ]'
finish kill
