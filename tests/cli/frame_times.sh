#!/usr/bin/env bash
# ctest driver (label cli): frame times are the decimal multiples of output_interval as the
# scenario writes them (RunLoop, outputTime()): frames.pvd, line.csv, deposit.csv and the
# timeseries.csv row of a frame say 0.3, not 0.30000000000000004 (3 * 0.1 in binary); the
# last frame is at the end also when 7 * (duration / 7) falls a rounding short of it.
# Usage: frame_times.sh ELECTRODEM_BINARY SCENARIOS_DIR OUT_DIR
set -uo pipefail
bin="$(realpath "$1")" scenarios="$(realpath "$2")" out="$3"
source "$(dirname "$(realpath "$0")")/lib.sh"
rm -rf "$out" && mkdir -p "$out" && cd "$out" || exit 1
export OMP_NUM_THREADS=1
times() { sed -n 's/.*<DataSet timestep="\([^"]*\)".*/\1/p' "$1" | tr '\n' ' '; }

"$bin" run "$scenarios/quickstart.toml" -q --out q --set scenario.output_interval=0.1 \
  --set scenario.duration=0.35 >/dev/null 2>&1 || fail "quickstart: exit $?"
[ "$(times q/frames.pvd)" = "0 0.1 0.2 0.3 0.35 " ] ||
  fail "quickstart, output_interval 0.1: frames.pvd times $(times q/frames.pvd)"
# The step that lands on a frame ends at its time (the steps between add dt in binary).
# grep without -q reads to the end: an early exit would SIGPIPE cut, which pipefail reports.
cut -d, -f2 q/timeseries.csv | grep -x 0.3 >/dev/null || fail "timeseries.csv has no row at t = 0.3"
"$bin" run "$scenarios/print_line.toml" -q --out p --set scenario.output_interval=0.05 \
  --set scenario.duration=0.2 >/dev/null 2>&1 || fail "print_line: exit $?"
[ "$(cut -d, -f1 p/line.csv | tail -n +2 | tr '\n' ' ')" = "0 0.05 0.1 0.15 0.2 " ] ||
  fail "print_line, output_interval 0.05: line.csv times $(cut -d, -f1 p/line.csv | tr '\n' ' ')"
[ "$(cut -d, -f1 p/deposit.csv | tail -n +2 | tr '\n' ' ')" = "0 0.05 0.1 0.15 0.2 " ] ||
  fail "print_line: deposit.csv times $(cut -d, -f1 p/deposit.csv | tr '\n' ' ')"
[ "$(times p/frames.pvd)" = "0 0.05 0.1 0.15 0.2 " ] ||
  fail "print_line: frames.pvd times $(times p/frames.pvd)"
# The default interval, duration / 7: the 8 frames, the last at the end (7 * (0.057 / 7) is
# 0.056999999999999995, which gave a frame there and a ninth at 0.057).
grep -v '^output_interval' "$scenarios/quickstart.toml" >default.toml
"$bin" run default.toml -q --out d --set scenario.duration=0.057 >/dev/null 2>&1 ||
  fail "default interval: exit $?"
[ "$(grep -c '<DataSet' d/frames.pvd)" -eq 8 ] && [ "$(times d/frames.pvd | awk '{print $NF}')" = 0.057 ] ||
  fail "default interval, duration 0.057: frames.pvd times $(times d/frames.pvd)"
[ "$failures" -eq 0 ] || {
  echo "$failures failure(s)"
  exit 1
}
echo "frame_times: all passed"
