#!/usr/bin/env bash
# ctest driver (label cli): [[feed]] (issue 15) on scenarios/print_line.toml, shortened. The
# series carries the feed's columns and counts; a run resumed from its older checkpoint (the
# feed's RNG, remainder and counters, the added particles) ends in the same files, bit for
# bit, as the uninterrupted one; a bad feed key is refused naming the key. The printed-line
# metrics (line.csv, the profiles, pictures, run.json and analysis.json's "line") too.
# Usage: feed.sh ELECTRODEM_BINARY SCENARIOS_DIR OUT_DIR
set -euo pipefail
bin="$1" scenarios="$2" out="$3"
rm -rf "$out" && mkdir -p "$out"
fail() { echo "FAIL: $*"; exit 1; }
short=("$scenarios/print_line.toml" --set scenario.duration=0.2 --set scenario.output_interval=0.05
       -q)

"$bin" run "${short[@]}" --checkpoint-every 0.07 --out "$out/ref" >/dev/null 2>&1
head -1 "$out/ref/timeseries.csv" | grep -q ',feed0_nozzle_x,feed0_nozzle_y,feed0_nozzle_z,feed0_requested,feed0_inserted,feed0_shortfall$' ||
  fail "timeseries.csv lacks the feed columns: $(head -1 "$out/ref/timeseries.csv")"
# The last row at t = 0.2 s: the nozzle at y = -0.8 + 2 * 0.2 = -0.4; 255 particles/s for
# 0.2 s less the last step's fraction per member: 49 or 50 requested, all placed or counted.
IFS=, read -r -a last <<<"$(tail -1 "$out/ref/timeseries.csv")"
n=${#last[@]}
[ "${last[$((n - 5))]}" = "-0.4" ] || fail "nozzle y ${last[$((n - 5))]}, expected -0.4"
req=${last[$((n - 3))]} ins=${last[$((n - 2))]} short_=${last[$((n - 1))]}
[ "$req" -ge 49 ] && [ "$req" -le 51 ] || fail "requested $req, expected 255/s x 0.2 s within 1"
[ $((ins + short_)) -eq "$req" ] || fail "inserted $ins + shortfall $short_ != requested $req"

# Printed-line metrics (docs/printing.md): a line.csv row per frame (t = 0 ... 0.2 s), the
# last with a deposit and finite numbers; the profiles, the pictures, run.json's "line".
[ "$(wc -l <"$out/ref/line.csv")" -eq 6 ] || fail "line.csv: $(wc -l <"$out/ref/line.csv") lines, expected 6"
head -1 "$out/ref/line.csv" | grep -q '^t,along_lo,along_hi,peak_height,width,' ||
  fail "line.csv header: $(head -1 "$out/ref/line.csv")"
IFS=, read -r -a row <<<"$(tail -1 "$out/ref/line.csv")"
for k in 3 4 5 6 7 8 9 10 11 12 13; do # peak ... ler_right: finite numbers
  [[ "${row[$k]}" =~ ^-?[0-9] ]] || fail "line.csv at t = 0.2 s: column $k is ${row[$k]}"
done
awk -v w="${row[4]}" 'BEGIN { exit !(w > 0.05 && w < 1.0) }' || fail "width ${row[4]} m not in (0.05, 1)"
for f in line_profile_across.csv line_profile_along.csv top_view.png cross_section.png; do
  [ -s "$out/ref/$f" ] || fail "no $f"
done
grep -q '"width_m": [0-9]' "$out/ref/run.json" || fail "run.json: no finite line width"
# The "line" object without its closing line (run.json has a comma after it).
line_json() { sed -n '/"line": {/,/}/p' "$1" | sed '$d'; }
"$bin" analyze "$out/ref" >/dev/null 2>&1 || fail "analyze failed"
[ "$(line_json "$out/ref/analysis.json")" = "$(line_json "$out/ref/run.json")" ] ||
  fail "analysis.json's line differs from run.json's: $(line_json "$out/ref/analysis.json")"

# Resume from the older of the two kept checkpoints (t = 0.07 s, the feed running).
cp -r "$out/ref" "$out/resumed"
newest=$(ls "$out/resumed/checkpoints" | grep '\.edc$' | tail -1)
rm "$out/resumed/checkpoints/$newest"
"$bin" run --resume "$out/resumed" -q >/dev/null 2>&1 || fail "--resume of the feed run failed"
for f in final.csv timeseries.csv frames.pvd line.csv line_profile_across.csv \
  line_profile_along.csv top_view.png cross_section.png $(cd "$out/ref" && ls frames/*.vtp); do
  cmp -s "$out/ref/$f" "$out/resumed/$f" || fail "--resume: $f differs from the uninterrupted run"
done
[ "$(line_json "$out/ref/run.json")" = "$(line_json "$out/resumed/run.json")" ] ||
  fail "--resume: run.json's line differs"

# Bad input: exit 2, the key named.
set +e
msg=$("$bin" check "$scenarios/print_line.toml" --set 'feed[0].cone_angle=120' 2>&1)
rc=$?
set -e
[ "$rc" -eq 2 ] || fail "cone_angle = 120: exit $rc, expected 2"
grep -q "feed\[0\].cone_angle" <<<"$msg" || fail "cone_angle = 120: message names no key: $msg"
# The line keys: a fraction out of range, "on" without a track.
set +e
msg=$("$bin" check "$scenarios/print_line.toml" --set analysis.line_fraction=1.5 2>&1)
rc=$?
set -e
[ "$rc" -eq 2 ] && grep -q "analysis.line_fraction" <<<"$msg" || fail "line_fraction = 1.5: $rc $msg"
set +e
msg=$("$bin" check "$scenarios/quickstart.toml" --set 'analysis.line="on"' 2>&1)
rc=$?
set -e
[ "$rc" -eq 2 ] && grep -q "analysis.line: no track" <<<"$msg" || fail "line = on without a feed: $rc $msg"
echo "feed: ok"
