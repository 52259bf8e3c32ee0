#!/usr/bin/env bash
# ctest driver (label cli): command-line options beyond the scenario runs.
# Usage: options.sh ELECTRODEM_BINARY SCENARIOS_DIR OUT_DIR
set -euo pipefail
bin="$1" scenarios="$2" out="$3"
rm -rf "$out" && mkdir -p "$out"
fail() { echo "FAIL: $*"; exit 1; }

# --series-every 10: 200 steps of 2.5e-4 s give 20 rows plus the header.
"$bin" run "$scenarios/quickstart.toml" --set scenario.duration=0.05 --set integrator.dt0=2.5e-4 \
  --series-every 10 --out "$out/every" -q >/dev/null
rows=$(($(wc -l <"$out/every/timeseries.csv") - 1))
steps=$(sed -n 's/.*"steps": \([0-9]*\).*/\1/p' "$out/every/run.json")
[ "$rows" -eq $((steps / 10)) ] || fail "--series-every 10: $rows rows for $steps steps"

# Started by mpirun with several ranks, sweep refuses (each rank would run every point into
# one folder); one rank runs as usual. (`mpirun electrodem run` is tests/mpi/cli_run.sh.)
for var in OMPI_COMM_WORLD_SIZE PMI_SIZE; do
  set +e
  msg=$(env "$var=3" "$bin" sweep "$scenarios/quickstart.toml" --vary scenario.duration=0.01 \
    --out "$out/mpi" 2>&1)
  rc=$?
  set -e
  [ "$rc" -eq 2 ] || fail "sweep under $var=3: exit $rc, expected 2"
  grep -q "started as 3 MPI ranks" <<<"$msg" || fail "sweep under $var=3: message: $msg"
  [ ! -e "$out/mpi" ] || fail "sweep under $var=3 wrote $out/mpi"
done
# check and analyze too: each rank would do the whole work (and print it).
for cmd in check analyze; do
  set +e
  if [ "$cmd" = check ]; then
    msg=$(env OMPI_COMM_WORLD_SIZE=2 "$bin" check "$scenarios/quickstart.toml" 2>&1)
  else
    msg=$(env OMPI_COMM_WORLD_SIZE=2 "$bin" analyze "$out/every" 2>&1)
  fi
  rc=$?
  set -e
  [ "$rc" -eq 2 ] || fail "$cmd under OMPI_COMM_WORLD_SIZE=2: exit $rc, expected 2: $msg"
  grep -q "electrodem $cmd was started as 2 MPI ranks" <<<"$msg" || fail "$cmd under mpirun: message: $msg"
done
[ ! -e "$out/every/analysis.json" ] || fail "analyze under mpirun wrote analysis.json"
env OMPI_COMM_WORLD_SIZE=1 "$bin" run "$scenarios/quickstart.toml" --set scenario.duration=0.01 \
  --out "$out/mpi1" -q >/dev/null || fail "run under OMPI_COMM_WORLD_SIZE=1 failed"

# Bad option values are bad input (exit 2) with a message naming the option.
for bad in 0 -3 x; do
  set +e
  msg=$("$bin" run "$scenarios/quickstart.toml" --series-every "$bad" --out "$out/bad" 2>&1)
  rc=$?
  set -e
  [ "$rc" -eq 2 ] || fail "--series-every $bad: exit $rc, expected 2"
  grep -q -- "--series-every" <<<"$msg" || fail "--series-every $bad: message lacks the option: $msg"
done
# The distribution's options, checked in every build (they act under mpirun).
for bad in "--rebalance-threshold 0.5" "--rebalance-threshold x" "--balance-weight volume" "--balance-every -3" "--balance-every 1.5"; do
  set +e
  # shellcheck disable=SC2086 # the option and its value are two words
  msg=$("$bin" run "$scenarios/quickstart.toml" $bad --out "$out/bad" 2>&1)
  rc=$?
  set -e
  [ "$rc" -eq 2 ] || fail "$bad: exit $rc, expected 2"
  grep -q -- "${bad%% *}" <<<"$msg" || fail "$bad: message lacks the option: $msg"
  [ ! -e "$out/bad" ] || fail "$bad wrote $out/bad"
done
# An unwritable log is found before anything is written.
set +e
msg=$("$bin" run "$scenarios/quickstart.toml" --log "$out/no/such/dir/run.log" --out "$out/nolog" 2>&1)
rc=$?
set -e
[ "$rc" -eq 2 ] || fail "--log in a missing folder: exit $rc, expected 2"
grep -q "no/such/dir/run.log" <<<"$msg" || fail "--log message lacks the path: $msg"
[ ! -e "$out/nolog" ] || fail "--log failure left an output folder behind"

# Determinism: the same scenario and seed give identical outputs, run to run.
for k in 1 2; do
  "$bin" run "$scenarios/example4_field_ionization.toml" --set scenario.duration=0.01 \
    --out "$out/det$k" -q >/dev/null 2>&1
done
for f in final.csv timeseries.csv frames/frame_0007.vtp; do
  cmp "$out/det1/$f" "$out/det2/$f" || fail "two identical runs differ in $f"
done

# SIGINT / SIGTERM: the running step finishes, the outputs so far are written, exit 128+signal.
for sig in INT TERM; do
  d="$out/sig$sig"
  "$bin" run "$scenarios/example4_field_ionization.toml" --out "$d" -q >/dev/null 2>&1 &
  pid=$!
  for _ in $(seq 1 300); do # wait (up to 30 s) until steps are being written
    [ -s "$d/timeseries.csv" ] && [ "$(wc -l <"$d/timeseries.csv")" -gt 2 ] && break
    sleep 0.1
  done
  kill -s "$sig" "$pid"
  set +e
  wait "$pid"
  rc=$?
  set -e
  want=130
  [ "$sig" = TERM ] && want=143
  [ "$rc" -eq "$want" ] || fail "SIG$sig: exit $rc, expected $want"
  grep -q '"exit_status": "interrupted"' "$d/run.json" || fail "SIG$sig: run.json does not say interrupted"
  [ -s "$d/final.csv" ] || fail "SIG$sig: no final.csv"
  ls "$d" | grep -q '\.tmp' && fail "SIG$sig: a temporary file was left behind"
done
# Threads: run.json and the summary line say how many and how they wait. The program runs with
# OMP_WAIT_POLICY=passive unless the environment chose a policy (driver/threads.hpp).
threads_of() { # threads_of DIR: run.json's threads object on one line
  sed -n 's/^  "threads": \(.*\),$/\1/p' "$1/run.json"
}
summary=$(env -u OMP_WAIT_POLICY -u GOMP_SPINCOUNT OMP_NUM_THREADS=2 "$bin" run "$scenarios/quickstart.toml" \
  --set scenario.duration=0.02 --out "$out/threads" -q)
[ "$(threads_of "$out/threads")" = '{"count": 2, "wait_policy": "passive", "set_by": "electrodem"}' ] ||
  fail "threads: run.json says $(threads_of "$out/threads")"
grep -qF ", 2 threads (wait passive) -> " <<<"$summary" || fail "threads: the summary line: $summary"
OMP_WAIT_POLICY=ACTIVE OMP_NUM_THREADS=1 "$bin" run "$scenarios/quickstart.toml" \
  --set scenario.duration=0.02 --out "$out/threads_env" -q >/dev/null
[ "$(threads_of "$out/threads_env")" = '{"count": 1, "wait_policy": "active", "set_by": "environment"}' ] ||
  fail "threads, OMP_WAIT_POLICY=ACTIVE: run.json says $(threads_of "$out/threads_env")"
env -u OMP_WAIT_POLICY GOMP_SPINCOUNT=1000 "$bin" run "$scenarios/quickstart.toml" \
  --set scenario.duration=0.02 --out "$out/threads_spin" -q >/dev/null
grep -qF '"wait_policy": "spin count 1000", "set_by": "environment"' "$out/threads_spin/run.json" ||
  fail "threads, GOMP_SPINCOUNT: run.json says $(threads_of "$out/threads_spin")"
# Progress off a terminal (stderr a file here): a line every --progress-every seconds of wall
# time with the time, the fraction and an ETA; none with 0 or -q; a negative value refused.
"$bin" run "$scenarios/quickstart.toml" --out "$out/progress" --progress-every 0.05 \
  >/dev/null 2>"$out/progress.err"
grep -qE '^electrodem: progress: t = [0-9.e-]+ s of 0.5 s \([0-9.]+%\), .*ETA' "$out/progress.err" ||
  fail "no progress line off a terminal: $(cat "$out/progress.err")"
for quiet in "--progress-every 0" "-q"; do
  "$bin" run "$scenarios/quickstart.toml" --out "$out/progress" --overwrite $quiet >/dev/null \
    2>"$out/p0.err" || fail "the run with $quiet: exit $?: $(cat "$out/p0.err")"
  ! grep -q "electrodem: progress:" "$out/p0.err" || fail "progress lines with $quiet: $(cat "$out/p0.err")"
done
set +e
msg=$("$bin" run "$scenarios/quickstart.toml" --out "$out/progress" --progress-every -1 2>&1)
rc=$?
set -e
[ "$rc" -eq 2 ] && grep -qF "got -1; accepted: a number of seconds >= 0" <<<"$msg" ||
  fail "--progress-every -1: exit $rc: $msg"
echo ok
