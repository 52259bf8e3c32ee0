#!/usr/bin/env bash
# Threads on an idle and on a shared machine: whole runs (the process's wall time) of the
# quickstart (44 particles, 0.5 s) and of Example 4 shortened to 0.1 s (2000 particles), with 1
# and 2 threads, first idle, then with a busy process (`yes`) on every core, started and ended
# by this script. Each configuration REPS times (default 3), alternating; prints the medians
# and the 2-thread/1-thread ratios as a Markdown table. The wait policy is the program's
# (driver/threads.hpp) unless OMP_WAIT_POLICY or GOMP_SPINCOUNT is set by the caller.
# BASE=OTHER_BINARY measures that binary too, alternating with the first in every repetition
# (same-run ratios against an earlier build).
# Usage: [BASE=OLD_BINARY] bench/threads_shared.sh [ELECTRODEM_BINARY] [REPS]
set -euo pipefail
cd "$(dirname "$0")/.."
bins=("${1:-build/release/apps/electrodem}")
[ -z "${BASE:-}" ] || bins+=("$BASE")
reps="${2:-3}"
work="$(mktemp -d)"
load=()
cleanup() {
  [ ${#load[@]} -eq 0 ] || kill "${load[@]}" 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT
declare -A args=(
  [quickstart]="scenarios/quickstart.toml"
  [example4_0.1s]="scenarios/example4_field_ionization.toml --set scenario.duration=0.1 --set scenario.output_interval=0.1"
)
seconds() { # seconds BINARY THREADS CASE
  local t0 t1
  t0=$(date +%s.%N)
  # shellcheck disable=SC2086
  OMP_NUM_THREADS="$2" "$1" run ${args[$3]} --out "$work/o" -q >/dev/null 2>&1
  t1=$(date +%s.%N)
  rm -rf "$work/o"
  echo "$t1 - $t0" | bc -l
}
median() { printf '%s\n' "$@" | sort -g | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }
declare -A res
measure() { # measure LABEL
  local c k b th
  for c in quickstart example4_0.1s; do
    declare -A got=()
    for k in $(seq 1 "$reps"); do
      for b in "${!bins[@]}"; do
        for th in 1 2; do got[$b,$th]+=" $(seconds "${bins[$b]}" "$th" "$c")"; done
      done
    done
    for b in "${!bins[@]}"; do
      for th in 1 2; do
        # shellcheck disable=SC2086
        res[$1,$c,$b,$th]=$(median ${got[$b,$th]})
      done
    done
    unset got
  done
}
measure idle
for _ in $(seq 1 "$(nproc)"); do
  yes >/dev/null &
  load+=($!)
done
sleep 1
measure loaded
kill "${load[@]}" 2>/dev/null || true
load=()
echo "| binary | run | machine | 1 thread [s] | 2 threads [s] | 2 threads / 1 thread |"
echo "|---|---|---|---:|---:|---:|"
for b in "${!bins[@]}"; do
  for c in quickstart example4_0.1s; do
    for m in idle loaded; do
      printf '| %s | %s | %s | %.2f | %.2f | %.2f |\n' "$([ "$b" -eq 0 ] && echo this || echo BASE)" \
        "$c" "$m" "${res[$m,$c,$b,1]}" "${res[$m,$c,$b,2]}" \
        "$(echo "${res[$m,$c,$b,2]} / ${res[$m,$c,$b,1]}" | bc -l)"
    done
  done
done
