#!/usr/bin/env bash
# ctest driver (label cli): --checkpoint-every and --resume. A run interrupted
# (SIGKILL, SIGINT) and resumed ends in the same files, bit for bit, as one never interrupted.
# Usage: checkpoint.sh ELECTRODEM_BINARY SCENARIOS_DIR OUT_DIR
set -euo pipefail
bin="$1" scenarios="$2" out="$3"
rm -rf "$out" && mkdir -p "$out"
fail() { echo "FAIL: $*"; exit 1; }
quick=("$scenarios/quickstart.toml" --set scenario.duration=0.15 -q)
verlet=("$scenarios/quickstart.toml" --set 'integrator.scheme="verlet"' --set integrator.dt=1e-4 -q)

# The files a resumed run must reproduce exactly.
same() { # same REF DIR WHAT
  local f
  for f in final.csv timeseries.csv frames.pvd $(cd "$1" && ls frames/*.vtp); do
    cmp -s "$1/$f" "$2/$f" || fail "$3: $f differs from the uninterrupted run"
  done
  for key in steps restarts simulated_time_s; do
    [ "$(grep "\"$key\"" "$1/run.json")" = "$(grep "\"$key\"" "$2/run.json")" ] ||
      fail "$3: run.json $key differs"
  done
}
count() { ls "$1/checkpoints" 2>/dev/null | grep -c '\.edc$' || true; }

# The uninterrupted runs: implicit (adaptive dt) and velocity Verlet (contacts and bonds).
"$bin" run "${quick[@]}" --checkpoint-every 0.02s --out "$out/ref" >/dev/null
[ "$(count "$out/ref")" -eq 2 ] || fail "--checkpoint-every: $(count "$out/ref") checkpoints kept, expected 2"
# 0.07 s: the kept checkpoints (0.42 s, 0.49 s) fall between frames (every 0.05 s), where
# velocity Verlet carries cached forces.
"$bin" run "${verlet[@]}" --checkpoint-every 0.07 --out "$out/vref" >/dev/null

# SIGKILL after a checkpoint: --resume continues from it.
"$bin" run "${quick[@]}" --checkpoint-every 0.02s --out "$out/kill" >/dev/null 2>&1 &
pid=$!
for _ in $(seq 1 600); do # wait (up to 60 s) for the first checkpoint
  [ "$(count "$out/kill")" -ge 1 ] && break
  sleep 0.1
done
kill -s KILL "$pid" 2>/dev/null || true
wait "$pid" 2>/dev/null || true
[ "$(count "$out/kill")" -ge 1 ] || fail "SIGKILL: no checkpoint was written"
"$bin" run --resume "$out/kill" -q >/dev/null || fail "--resume after SIGKILL failed"
same "$out/ref" "$out/kill" "SIGKILL + --resume"

# SIGINT: the run writes a checkpoint, says how to resume, exits 130.
"$bin" run "${quick[@]}" --checkpoint-every 0.02s --out "$out/int" >/dev/null 2>"$out/int.err" &
pid=$!
for _ in $(seq 1 600); do
  [ -s "$out/int/timeseries.csv" ] && [ "$(wc -l <"$out/int/timeseries.csv")" -gt 2 ] && break
  sleep 0.1
done
kill -s INT "$pid"
set +e
wait "$pid"
rc=$?
set -e
[ "$rc" -eq 130 ] || fail "SIGINT: exit $rc, expected 130"
grep -q -- "electrodem run --resume $out/int" "$out/int.err" || fail "SIGINT: no resume hint: $(cat "$out/int.err")"
"$bin" run --resume "$out/int" -q >/dev/null || fail "--resume after SIGINT failed"
same "$out/ref" "$out/int" "SIGINT + --resume"
grep -q '"exit_status": "success"' "$out/int/run.json" || fail "resumed run.json does not say success"

# Velocity Verlet: resume from the older checkpoint (the newest removed).
cp -r "$out/vref" "$out/vold"
rm "$out/vold/checkpoints/$(ls "$out/vold/checkpoints" | tail -n 1)"
"$bin" run --resume "$out/vold" -q >/dev/null || fail "--resume (verlet) failed"
same "$out/vref" "$out/vold" "verlet --resume"

# Charges that evolve ([charging] field charging, a grounded substrate where the binder's
# charge decays) are part of the state: checkpoint format 8 saves them, the resume from the
# older checkpoint ends in the same files, and the charges did change.
charging=("${verlet[@]}" --set charging.field=true --set charging.ion_density=1e13
  --set walls.0.grounded=true --set species.0.charge_relaxation_time=0.05 --checkpoint-every 0.07)
"$bin" run "${charging[@]}" --out "$out/cref" >/dev/null || fail "the charging run failed"
head -c 12 "$out/cref/checkpoints/$(ls "$out/cref/checkpoints" | tail -n 1)" | tail -c 4 | od -An -tu4 |
  grep -qw 8 || fail "charging: the checkpoint is not of format 8"
cp -r "$out/cref" "$out/cold"
rm "$out/cold/checkpoints/$(ls "$out/cold/checkpoints" | tail -n 1)"
"$bin" run --resume "$out/cold" -q >/dev/null || fail "--resume (charging) failed"
same "$out/cref" "$out/cold" "charging --resume"
"$bin" run "${verlet[@]}" --checkpoint-every 0.07 --out "$out/cnone" >/dev/null
cmp -s "$out/cref/final.csv" "$out/cnone/final.csv" && fail "charging: the charges did not change"

# A store sorted by cell every 13 steps ([neighbors] sort_every): a checkpoint holds the
# sorted order, the resume continues from it bit for bit, and final.csv still lists the
# particles by id, as the unsorted run does.
"$bin" run "${verlet[@]}" --set neighbors.sort_every=13 --checkpoint-every 0.07 --out "$out/sref" >/dev/null
cp -r "$out/sref" "$out/sold"
rm "$out/sold/checkpoints/$(ls "$out/sold/checkpoints" | tail -n 1)"
"$bin" run --resume "$out/sold" -q >/dev/null || fail "--resume (sorted store) failed"
same "$out/sref" "$out/sold" "sorted store --resume"
[ "$(cut -d, -f1 "$out/sref/final.csv")" = "$(cut -d, -f1 "$out/vref/final.csv")" ] ||
  fail "sorted store: final.csv does not list the particles by id"

# A corrupt newest checkpoint: a warning naming it, then the older one is used.
cp -r "$out/vref" "$out/vbad"
newest="$out/vbad/checkpoints/$(ls "$out/vbad/checkpoints" | tail -n 1)"
printf '\xff' | dd of="$newest" bs=1 seek=100 conv=notrunc status=none
"$bin" run --resume "$out/vbad" -q >/dev/null 2>"$out/vbad.err" || fail "--resume with a corrupt newest checkpoint failed"
grep -q "$newest.*checksum.*older" "$out/vbad.err" || fail "corrupt checkpoint: no warning: $(cat "$out/vbad.err")"
same "$out/vref" "$out/vbad" "--resume from the older checkpoint"

# No usable checkpoint at all: bad input (exit 2) naming the file and the problem.
cp -r "$out/vref" "$out/vnone"
for f in "$out/vnone"/checkpoints/*.edc; do truncate -s 50 "$f"; done
set +e
msg=$("$bin" run --resume "$out/vnone" -q 2>&1)
rc=$?
set -e
[ "$rc" -eq 2 ] || fail "truncated checkpoints: exit $rc, expected 2"
grep -q "checkpoint_.*\.edc: truncated" <<<"$msg" || fail "truncated checkpoints: message: $msg"

# Bad values and combinations are bad input.
for bad in 0 -1 x 5h 1e400s; do
  set +e
  msg=$("$bin" run "$scenarios/quickstart.toml" --checkpoint-every "$bad" --out "$out/bad" 2>&1)
  rc=$?
  set -e
  [ "$rc" -eq 2 ] || fail "--checkpoint-every $bad: exit $rc, expected 2"
  grep -q -- "--checkpoint-every" <<<"$msg" || fail "--checkpoint-every $bad: message: $msg"
done
set +e
"$bin" run "$scenarios/quickstart.toml" --resume "$out/ref" >/dev/null 2>&1
rc1=$?
"$bin" run --resume "$out/no/such/dir" >/dev/null 2>&1
rc2=$?
"$bin" run --resume "$out/ref" --series-every 7 >/dev/null 2>&1
rc3=$?
set -e
[ "$rc1" -eq 2 ] || fail "a scenario with --resume: exit $rc1, expected 2"
[ "$rc2" -eq 2 ] || fail "--resume of a missing folder: exit $rc2, expected 2"
[ "$rc3" -eq 2 ] || fail "--resume with another --series-every: exit $rc3, expected 2"
echo ok
