#!/usr/bin/env bash
# The whole of `electrodem run` on one process and spread over MPI ranks (BENCHMARKS.md
# "mpirun electrodem run"): each scenario on 1 thread, 2 threads and 2 ranks of 1 thread,
# REPS rounds with the configurations alternating; the wall time of the whole run (reading,
# packing, every output) from /usr/bin/time, medians and same-run ratios. Every run is
# checked to end where the one-process run of 1 thread ends (final.csv byte for byte).
# SHARED=1: one busy process per core runs beside them (a shared machine).
# BASELINE=path/to/another/electrodem: that binary's 1 thread and 2 ranks join the rounds
# (columns "base"), for a before/after of a change on the same machine in the same run.
# Usage: bench/mpi_run.sh [BUILD_DIR]
# Environment: REPS=3, CASES="example4_field_ionization:0.3 print_line:0.8" (scenario:duration)
set -euo pipefail
cd "$(dirname "$0")/.."
bin="${1:-build/release}/apps/electrodem"
[ -x "$bin" ] || { echo "no $bin: build the release preset first"; exit 2; }
REPS=${REPS:-3}
CASES=${CASES:-"example4_field_ionization:0.3 print_line:0.8"}
mpi=(mpiexec --allow-run-as-root --oversubscribe)
# shellcheck source=bench/common.sh
source bench/common.sh
configs="t1 t2 r2"
header='| scenario (duration) | 1 thread [s] | 2 threads [s] | 2 ranks [s] | 2 threads / 1 | 2 ranks / 1 | 2 ranks / 2 threads |'
if [ -n "${BASELINE:-}" ]; then
  [ -x "$BASELINE" ] || { echo "BASELINE=$BASELINE: not an executable"; exit 2; }
  configs="t1 t2 r2 b1 b2"
  header+=' base 1 thread [s] | base 2 ranks [s] | base / this, 1 thread | base / this, 2 ranks |'
fi
table_header "$header" >"$work/table"
for c in $CASES; do
  IFS=: read -r name duration <<<"$c"
  scenario=scenarios/$name.toml
  sets=(--set neighbors.sort_every=0 --set "scenario.duration=$duration")
  declare -A t=()
  for ((rep = 0; rep < REPS; rep++)); do
    for config in $configs; do
      out=$work/$name.$config.$rep
      case $config in
        t1) cmd=(env OMP_NUM_THREADS=1 "$bin" run -q "$scenario" "${sets[@]}" --out "$out") ;;
        t2) cmd=(env OMP_NUM_THREADS=2 "$bin" run -q "$scenario" "${sets[@]}" --out "$out") ;;
        r2) cmd=(env OMP_NUM_THREADS=1 "${mpi[@]}" -x OMP_NUM_THREADS -n 2 "$bin" run -q "$scenario" "${sets[@]}" --out "$out" --log "$out.log") ;;
        b1) cmd=(env OMP_NUM_THREADS=1 "$BASELINE" run -q "$scenario" "${sets[@]}" --out "$out") ;;
        b2) cmd=(env OMP_NUM_THREADS=1 "${mpi[@]}" -x OMP_NUM_THREADS -n 2 "$BASELINE" run -q "$scenario" "${sets[@]}" --out "$out" --log "$out.log") ;;
      esac
      /usr/bin/time -f '%e' "${cmd[@]}" >/dev/null 2>"$work/err"
      s=$(tail -1 "$work/err")
      echo "$name $config round $rep: $s s"
      t[$config]+="$s "
      # Each binary's runs against its own 1-thread run (a change may move one process's bits).
      ref=t1
      [ "${config:0:1}" = b ] && ref=b1
      if [ "$config" != "$ref" ]; then
        cmp -s "$work/$name.$ref.$rep/final.csv" "$out/final.csv" || echo "  WARNING: $config final.csv differs from $ref's"
      fi
      case $config in r2 | b2) grep 'distributed:' "$out.log" | sed 's/^/  /' ;; esac
    done
  done
  for config in $configs; do t[$config]=$(tr ' ' '\n' <<<"${t[$config]}" | grep . | median); done
  row=$(awk -v n="$name ($duration s)" -v a="${t[t1]}" -v b="${t[t2]}" -v c="${t[r2]}" \
    'BEGIN {printf "| %s | %.2f | %.2f | %.2f | %.2fx | %.2fx | %.2fx |", n, a, b, c, a/b, a/c, b/c}')
  if [ -n "${BASELINE:-}" ]; then
    row+=$(awk -v a="${t[t1]}" -v c="${t[r2]}" -v d="${t[b1]}" -v e="${t[b2]}" \
      'BEGIN {printf " %.2f | %.2f | %.2fx | %.2fx |", d, e, d/a, e/c}')
  fi
  echo "$row" >>"$work/table"
  unset t
done
echo
cat "$work/table"
