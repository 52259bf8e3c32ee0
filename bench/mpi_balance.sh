#!/usr/bin/env bash
# The load balance of `mpirun -np 2 electrodem run` (BENCHMARKS.md "load balance"): each
# scenario with the partition's weights and rebalance threshold of each configuration,
# REPS rounds with the configurations alternating. Per run: the wall time of the whole run,
# the steps' imbalance from balance.csv (the sum over the placement intervals of the
# slowest rank's busy time over the mean one's: 1 is perfect), Zoltan's calls and the
# seconds of the placements (the --log line). Medians over the rounds. Every run is checked
# to end where the first configuration's run ends (final.csv byte for byte).
# SHARED=1: one busy process per core runs beside them (a shared machine); SHARED=core0: one
# pinned to core 0 (mpirun binds rank 0 there: one rank's core shared).
# Usage: bench/mpi_balance.sh [BUILD_DIR]
# Environment: REPS=3, CASES="example4_field_ionization:0.3 print_line:0.8",
#   CONFIGS="count:1 pairs:1 pairs:1.03 pairs:1.03:speed" (weight:threshold[:speed]; speed:
#   --speed-shares; count:1 is Zoltan by count at every placement, the earlier behaviour)
set -euo pipefail
cd "$(dirname "$0")/.."
bin="${1:-build/release}/apps/electrodem"
[ -x "$bin" ] || { echo "no $bin: build the release preset first"; exit 2; }
REPS=${REPS:-3}
CASES=${CASES:-"example4_field_ionization:0.3 print_line:0.8"}
CONFIGS=${CONFIGS:-"count:1 pairs:1 pairs:1.03 pairs:1.03:speed"}
mpi=(mpiexec --allow-run-as-root --oversubscribe -x OMP_NUM_THREADS -n 2)
# shellcheck source=bench/common.sh
source bench/common.sh
# The whole run's imbalance: sum over intervals of steps * max busy, over steps * mean busy.
imbalance() {
  awk -F, 'NR == 1 { for (k = 1; k <= NF; ++k) if ($k ~ /^busy_ms_per_step_/) c[++n] = k; next }
    { m = 0; s = 0; for (k = 1; k <= n; ++k) { v = $c[k]; s += v; if (v > m) m = v }
      most += $2 * m; mean += $2 * s / n }
    END { printf "%.4f\n", (mean > 0 ? most / mean : 1) }' "$1"
}
printf '| scenario (duration) | weight | threshold | shares | wall [s] | imbalance | Zoltan calls / placements | placements [s] |\n|---|---|---:|---|---:|---:|---:|---:|\n' >"$work/table"
for c in $CASES; do
  IFS=: read -r name duration <<<"$c"
  sets=(--set neighbors.sort_every=0 --set "scenario.duration=$duration")
  declare -A wall=() imb=() calls=() placed=() seconds=()
  for ((rep = 0; rep < REPS; rep++)); do
    first=""
    for config in $CONFIGS; do
      IFS=: read -r weight threshold speed <<<"$config"
      shares=()
      [ "$speed" = speed ] && shares=(--speed-shares)
      out=$work/$name.$weight.$threshold.$speed.$rep
      /usr/bin/time -f '%e' env OMP_NUM_THREADS=1 "${mpi[@]}" "$bin" run -q "scenarios/$name.toml" \
        "${sets[@]}" --balance-weight "$weight" --rebalance-threshold "$threshold" "${shares[@]}" --out "$out" \
        --log "$out.log" >/dev/null 2>"$work/err"
      s=$(tail -1 "$work/err")
      line=$(grep 'distributed:' "$out.log")
      # "redistributions S (P, Z partitioned)"
      read -r rs np nz < <(sed -n 's/.*redistributions \([0-9.e+-]*\) (\([0-9]*\), \([0-9]*\) partitioned).*/\1 \2 \3/p' <<<"$line")
      i=$(imbalance "$out/balance.csv")
      echo "$name $config round $rep: $s s, imbalance $i, Zoltan $nz of $np placements ($rs s)"
      wall[$config]+="$s " imb[$config]+="$i " calls[$config]+="$nz " placed[$config]+="$np " seconds[$config]+="$rs "
      if [ -z "$first" ]; then
        first=$out
      else
        cmp -s "$first/final.csv" "$out/final.csv" || echo "  WARNING: $config final.csv differs from the first configuration's"
      fi
    done
  done
  for config in $CONFIGS; do
    IFS=: read -r weight threshold speed <<<"$config"
    m() { tr ' ' '\n' <<<"$1" | grep . | median; }
    printf '| %s (%s s) | %s | %s | %s | %.2f | %.3f | %s / %s | %.3f |\n' "$name" "$duration" "$weight" \
      "$threshold" "${speed:-equal}" "$(m "${wall[$config]}")" "$(m "${imb[$config]}")" "$(m "${calls[$config]}")" \
      "$(m "${placed[$config]}")" "$(m "${seconds[$config]}")" >>"$work/table"
  done
  unset wall imb calls placed seconds
done
echo
cat "$work/table"
