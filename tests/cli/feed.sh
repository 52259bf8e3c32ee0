#!/usr/bin/env bash
# ctest driver (label cli): [[feed]] (issue 15) on scenarios/print_line.toml, shortened. The
# series carries the feed's columns and counts; a run resumed from its older checkpoint (the
# feed's RNG, remainder and counters, the added particles) ends in the same files, bit for
# bit, as the uninterrupted one; a bad feed key is refused naming the key.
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

# Resume from the older of the two kept checkpoints (t = 0.07 s, the feed running).
cp -r "$out/ref" "$out/resumed"
newest=$(ls "$out/resumed/checkpoints" | grep '\.edc$' | tail -1)
rm "$out/resumed/checkpoints/$newest"
"$bin" run --resume "$out/resumed" -q >/dev/null 2>&1 || fail "--resume of the feed run failed"
for f in final.csv timeseries.csv frames.pvd $(cd "$out/ref" && ls frames/*.vtp); do
  cmp -s "$out/ref/$f" "$out/resumed/$f" || fail "--resume: $f differs from the uninterrupted run"
done

# The same with a charge spread on the binder (docs/fields.md): its draws come from the feed's
# stream, which the checkpoint carries, so the resumed run is still bit for bit the same, and
# the charges (through the field) change the run.
"$bin" run "${short[@]}" --set species[0].charge_spread=0.3 --checkpoint-every 0.07 \
  --out "$out/spread" >/dev/null 2>&1 || fail "the run with a charge spread failed"
cmp -s "$out/ref/final.csv" "$out/spread/final.csv" && fail "a charge spread changed nothing"
cp -r "$out/spread" "$out/spread_resumed"
newest=$(ls "$out/spread_resumed/checkpoints" | grep '\.edc$' | tail -1)
rm "$out/spread_resumed/checkpoints/$newest"
"$bin" run --resume "$out/spread_resumed" -q >/dev/null 2>&1 || fail "--resume with a spread failed"
for f in final.csv timeseries.csv; do
  cmp -s "$out/spread/$f" "$out/spread_resumed/$f" || fail "--resume with a spread: $f differs"
done

# Bad input: exit 2, the key named.
set +e
msg=$("$bin" check "$scenarios/print_line.toml" --set 'feed[0].cone_angle=120' 2>&1)
rc=$?
set -e
[ "$rc" -eq 2 ] || fail "cone_angle = 120: exit $rc, expected 2"
grep -q "feed\[0\].cone_angle" <<<"$msg" || fail "cone_angle = 120: message names no key: $msg"
echo "feed: ok"
