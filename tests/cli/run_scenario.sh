#!/usr/bin/env bash
# ctest driver (label cli): runs one shipped scenario for a short time through the CLI, checks
# every output exists and parses, and that scenario.resolved.toml reproduces the run exactly.
# Usage: run_scenario.sh ELECTRODEM_BINARY SCENARIO OUT_DIR DURATION
set -euo pipefail
bin="$1" scenario="$2" out="$3" duration="$4"
rm -rf "$out" && mkdir -p "$out"
"$bin" check "$scenario"
"$bin" run "$scenario" --out "$out/a" --set "scenario.duration=$duration" -q --log "$out/run.log"
# The log names the run, has a line per frame and ends with the summary.
grep -q "frame 1: t = " "$out/run.log" || { echo "run.log lacks frame lines"; exit 1; }
tail -n 1 "$out/run.log" | grep -q " steps, .* restarts, final dt" || { echo "run.log lacks the summary"; exit 1; }
for f in timeseries.csv final.csv run.json scenario.resolved.toml frames.pvd frames/frame_0000.vtp \
         frames/frame_0000.png montage.png; do
  [ -s "$out/a/$f" ] || { echo "missing or empty output: $out/a/$f"; exit 1; }
done
# timeseries.csv: a header and at least one row, every row with the header's column count.
awk -F, 'NR == 1 { n = NF; next } NF != n { print "bad row " NR ": " NF " columns, header " n; bad = 1 }
         END { if (NR < 2) { print "no rows"; bad = 1 } exit bad }' "$out/a/timeseries.csv"
grep -q '"exit_status": "success"' "$out/a/run.json" || { echo "run.json does not say success"; exit 1; }
grep -q '<VTKFile type="PolyData"' "$out/a/frames/frame_0000.vtp" || { echo "frame is not VTK PolyData"; exit 1; }
# The resolved scenario is valid and reproduces the run bit for bit.
"$bin" check "$out/a/scenario.resolved.toml"
"$bin" run "$out/a/scenario.resolved.toml" --out "$out/b" -q
cmp "$out/a/final.csv" "$out/b/final.csv" || { echo "resolved scenario does not reproduce the run"; exit 1; }
cmp "$out/a/scenario.resolved.toml" "$out/b/scenario.resolved.toml" || { echo "resolved scenario is not a fixed point"; exit 1; }
echo "ok: $scenario"
