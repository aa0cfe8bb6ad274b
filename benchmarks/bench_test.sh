#!/usr/bin/env bash
# The benchmark executables on tiny runs: the same seed gives the same CSV bit for bit and another
# seed does not, every method and parameter the README promises is there, every CSV column is
# documented in benchmarks/README.md, plot.py draws, and bad flags are refused with exit 2.
# Arguments: <folder of the benchmark executables> <source dir>.
set -euo pipefail
bin=$1
src=$2
# shellcheck source=../tests/shell_check.sh
source "$src/tests/shell_check.sh"
quiet() { "$@" >/dev/null 2>"$work/stderr" || { cat "$work/stderr"; return 1; }; }

paper=(--trials 4 --sigmas 0.5,1 --kinds b,e)
quiet "$bin/paper_experiment" --out "$work/p1" --seed 3 "${paper[@]}"
quiet "$bin/paper_experiment" --out "$work/p2" --seed 3 "${paper[@]}"
quiet "$bin/paper_experiment" --out "$work/p3" --seed 4 "${paper[@]}"
for f in paper_experiment.csv paper_experiment_ground.csv; do
  check "$f: same seed, same file" 'cmp -s "$work/p1/$f" "$work/p2/$f"'
  check "$f: another seed, another file" '! cmp -s "$work/p1/$f" "$work/p3/$f"'
done
# A noise level's trials are the same whatever other levels are listed (seeded by its value).
quiet "$bin/paper_experiment" --out "$work/p4" --seed 3 --trials 4 --sigmas 1 --kinds b,e
check "paper_experiment: sigma 1 alone gives the rows of sigma 1 in a list" \
  '[ -n "$(grep "^[be],1," "$work/p4/paper_experiment.csv")" ] &&
   [ "$(grep "^[be],1," "$work/p1/paper_experiment.csv")" = "$(grep "^[be],1," "$work/p4/paper_experiment.csv")" ]'
for m in closed_form refined opencv_static; do
  check "paper_experiment: $m on kind b" 'grep -q "^b,0.5,$m,roll,deg,4,4," "$work/p1/paper_experiment.csv"'
done
for m in opencv_pnp_ippe opencv_pnp_iterative opencv_pnp_sqpnp; do
  check "paper_experiment: $m on kind e" 'grep -q "^e,1,$m,ground@far,m,4,4," "$work/p1/paper_experiment.csv"'
  check "paper_experiment: no $m on kind b" '! grep -q "^b,[^,]*,$m," "$work/p1/paper_experiment.csv"'
done
# kinds x sigmas x (3 methods, +3 PnP on e) x 7 parameters
check "paper_experiment: row count" '[ $(($(wc -l <"$work/p1/paper_experiment.csv") - 1)) -eq $(( (2*3 + 2*6) * 7 )) ]'
check "paper_experiment: 20 ground points per kind b method" \
  '[ $(grep -c "^b,0.5,refined," "$work/p1/paper_experiment_ground.csv") -eq 20 ]'
check "paper_experiment: the target table" 'grep -q "Target, kind (b) at σ = 0.5 px" "$work/p1/paper_experiment.md"'

road=(--frames 20 --classes C,D --points_per_line 6)
quiet "$bin/undulating_road" --out "$work/r1" "${road[@]}"
quiet "$bin/undulating_road" --out "$work/r2" "${road[@]}"
quiet "$bin/undulating_road" --out "$work/r3" --seed 77 "${road[@]}"
for f in undulating_road.csv undulating_road_series.csv; do
  check "$f: same seed, same file" 'cmp -s "$work/r1/$f" "$work/r2/$f"'
  check "$f: another seed, another file" '! cmp -s "$work/r1/$f" "$work/r3/$f"'
done
for m in opencv_static closed_form height_from_row refined_per_frame refined_mount; do
  check "undulating_road: $m on class D" 'grep -q "^D,6,$m,ground@20m,m,20," "$work/r1/undulating_road.csv"'
  check "undulating_road: $m in the series" '[ $(grep -c "^C,[^,]*,[^,]*,$m," "$work/r1/undulating_road_series.csv") -eq 20 ]'
done
check "undulating_road: the truth in the series" '[ $(grep -c "^D,[^,]*,[^,]*,truth," "$work/r1/undulating_road_series.csv") -eq 20 ]'

eff=(--trials 10 --sigmas 0.5,1 --outliers 0.1)
quiet "$bin/efficiency" --out "$work/e1" --seed 5 "${eff[@]}"
quiet "$bin/efficiency" --out "$work/e2" --seed 5 "${eff[@]}"
quiet "$bin/efficiency" --out "$work/e3" --seed 6 "${eff[@]}"
check "efficiency.csv: same seed, same file" 'cmp -s "$work/e1/efficiency.csv" "$work/e2/efficiency.csv"'
check "efficiency.csv: another seed, another file" '! cmp -s "$work/e1/efficiency.csv" "$work/e3/efficiency.csv"'
# 2 sigmas x 2 methods + 1 outlier level x 4 methods, x 5 parameters
check "efficiency: row count" '[ $(($(wc -l <"$work/e1/efficiency.csv") - 1)) -eq 40 ]'
check "efficiency: refined_cauchy with outliers" 'grep -q "^0.5,0.1,refined_cauchy,roll,10,10," "$work/e1/efficiency.csv"'

quiet "$bin/speed" --out "$work/s" --benchmark_min_time=0.01 \
  --benchmark_filter='BM_ClosedForm_NoDistortion|BM_SolvePnP_IPPE_NoDistortion'
check "speed: two benchmarks in the CSV" '[ $(($(wc -l <"$work/s/speed.csv") - 1)) -eq 2 ]'
check "speed: the IPPE ratio" 'grep -q "^| closed form vs IPPE, no distortion | [0-9.]*× |" "$work/s/speed.md"'
check "speed: ratios not run are said so" 'grep -q "with distortion | not run |" "$work/s/speed.md"'

# Every CSV column is documented in benchmarks/README.md as `name`.
for csv in "$work"/p1/*.csv "$work"/r1/*.csv "$work"/e1/*.csv "$work"/s/*.csv; do
  for column in $(head -1 "$csv" | tr ',' ' '); do
    check "$(basename "$csv"): column $column documented" 'grep -qF "\`$column\`" "$src/benchmarks/README.md"'
  done
done

# The plots, where Debian's matplotlib is installed.
python=""
for p in /usr/bin/python3 python3; do
  if command -v "$p" >/dev/null && "$p" -c 'import matplotlib' 2>/dev/null; then python=$p; break; fi
done
if [ -n "$python" ]; then
  cp "$work"/r1/*.csv "$work"/e1/*.csv "$work/p1/"
  quiet "$python" "$src/benchmarks/plot.py" "$work/p1"
  for png in paper_experiment_fig6.png undulating_road_C.png undulating_road_D.png efficiency.png; do
    check "plot.py: $png" '[ -s "$work/p1/$png" ]'
  done
else
  echo "note: no matplotlib, plot.py not checked"
fi

# Bad flags: exit 2 and a message naming the flag.
bad() {  # $1: the flag named in the message, then the command
  local flag=$1; shift
  set +e
  "$@" >/dev/null 2>"$work/bad"
  local code=$?
  set -e
  check "$* -> exit 2 naming $flag (got $code: $(head -1 "$work/bad"))" \
    '[ $code -eq 2 ] && grep -q -- "$flag" "$work/bad"'
}
bad --kinds "$bin/paper_experiment" --out "$work/x" --kinds b,z
bad --sigmas "$bin/paper_experiment" --out "$work/x" --sigmas 0.5,abc
bad --out "$bin/paper_experiment"
bad --trials "$bin/efficiency" --out "$work/x" --trials 1
bad --outliers "$bin/efficiency" --out "$work/x" --outliers 1.5
bad --classes "$bin/undulating_road" --out "$work/x" --classes C,X
bad --points_per_line "$bin/undulating_road" --out "$work/x" --points_per_line 2.5
bad --out "$bin/speed"

finish bench_test
