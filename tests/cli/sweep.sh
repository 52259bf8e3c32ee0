#!/usr/bin/env bash
# ctest driver (label cli): `electrodem sweep` (docs/sweep.md). A bad
# --vary value or key is refused before anything runs; a 2 x 2 grid with --jobs 2 gives
# sweep.csv (4 rows with the values and the metrics) and the plots; running it again reruns
# nothing; an interrupted point resumes from its checkpoint; a failing point is recorded while
# the others finish (and rerun only with --retry-failed); --zip pairs the lists; a folder of
# another sweep is refused; --emit, the points run by hand as Slurm would, then --collect give
# the local sweep's metric columns, and --collect refuses a manifest or a point's scenario edited
# since (naming the point, the key and both values); one key in two spellings is refused; SIGINT
# stops the running points with checkpoints, exit 130;
# kill -9 of the sweep takes its points with it and an immediate rerun resumes them.
# Usage: sweep.sh ELECTRODEM_BINARY OUT_DIR
set -euo pipefail
bin="$1" out="$2"
rm -rf "$out" && mkdir -p "$out"
export OMP_NUM_THREADS=1
fail() { echo "FAIL: $*"; exit 1; }

# sweeps ARGS...: runs electrodem sweep, leaves its exit code in $rc and stderr in $msg.
sweeps() {
  set +e
  msg=$("$bin" sweep "$@" 2>&1 >/dev/null)
  rc=$?
  set -e
}
# column CSV NAME: the values of column NAME (by its header), one per line (no quoted commas).
column() {
  awk -F, -v name="$2" 'NR == 1 { for (i = 1; i <= NF; ++i) if ($i == name) c = i; next }
                        { print $c }' "$1"
}

# The three-sphere shot (tests/cli/fixtures/shot.toml); "remove" lets particle 1 leave.
cp "$(dirname "$0")/fixtures/shot.toml" "$out/shot.toml"
scn="$out/shot.toml"
grid=(--set domain.on_exit=remove --vary scenario.duration=0.1,0.2
      --vary scenario.output_interval=0.05,0.1)

# 1. Refused up front (exit 2), naming the key and the value; nothing is run or written.
sweeps "$scn" --vary scenario.duration=0.1,-1 --out "$out/bad" -q
[ "$rc" -eq 2 ] || fail "bad value: exit $rc: $msg"
grep -qF "scenario.duration" <<<"$msg" && grep -qF -- "-1" <<<"$msg" || fail "bad value: $msg"
[ ! -e "$out/bad" ] || fail "bad value: the sweep folder was made"
sweeps "$scn" --vary scenario.durashun=0.1 --out "$out/bad" -q
[ "$rc" -eq 2 ] && grep -qF "durashun" <<<"$msg" || fail "bad key: exit $rc: $msg"
sweeps "$scn" --vary scenario.duration=0.1 --metric no.such --out "$out/bad" -q
[ "$rc" -eq 2 ] && grep -qF "no.such" <<<"$msg" || fail "bad metric: exit $rc: $msg"
# One key in two spellings (the second would win silently), or in --set and --vary.
sweeps "$scn" --vary 'species[0].density=1000,2000' --vary species.0.density=3000 --out "$out/bad" -q
[ "$rc" -eq 2 ] && grep -qF -- "--vary species[0].density and --vary species.0.density name one key" <<<"$msg" ||
  fail "two spellings: exit $rc: $msg"
sweeps "$scn" --set species.density=1000 --vary 'species[0].density=3000' --out "$out/bad" -q
[ "$rc" -eq 2 ] && grep -qF -- "--set species.density=1000 and --vary species[0].density name one key" <<<"$msg" ||
  fail "--set and --vary: exit $rc: $msg"
[ ! -e "$out/bad" ] || fail "two spellings: the sweep folder was made"

# 2. The grid, two at a time; checkpoints so that a point can be resumed below.
sweeps "$scn" "${grid[@]}" --jobs 2 --checkpoint-every 0.05s --out "$out/grid"
[ "$rc" -eq 0 ] || fail "grid: exit $rc: $msg"
csv="$out/grid/sweep.csv"
[ "$(wc -l <"$csv")" -eq 5 ] || fail "grid: sweep.csv rows: $(cat "$csv")"
head -1 "$csv" | grep -q '^point,folder,scenario.duration,scenario.output_interval,status,exit_code,wall_time_s,simulated_time_s,steps,' ||
  fail "grid: header $(head -1 "$csv")"
[ "$(column "$csv" scenario.duration | tr '\n' ' ')" = "0.1 0.1 0.2 0.2 " ] || fail "grid: values"
[ "$(column "$csv" status | sort -u)" = success ] || fail "grid: status $(column "$csv" status)"
[ "$(column "$csv" simulated_time_s | tr '\n' ' ')" = "0.1 0.1 0.2 0.2 " ] ||
  fail "grid: simulated times $(column "$csv" simulated_time_s)"
[ "$(column "$csv" lost | tr '\n' ' ')" = "1 1 1 1 " ] || fail "grid: lost"
# The plots: by default of the deposit's main measures only (no solver diagnostics), each
# against each key and as a heat map.
for p in deposit.deposited_fraction deposit.transfer_efficiency deposit.footprint_area_m2 \
  deposit.mean_thickness_m; do
  for q in "${p}_vs_scenario.duration" "${p}_vs_scenario.output_interval" "${p}_map"; do
    [ -s "$out/grid/plots/$q.png" ] || fail "grid: no plot $q.png: $(ls "$out/grid/plots")"
  done
done
[ "$(ls "$out/grid/plots" | wc -l)" -eq 12 ] || fail "grid: other plots: $(ls "$out/grid/plots")"
grep -q '"folder": "points/scenario.duration=0.1_scenario.output_interval=0.05"' \
  "$out/grid/sweep.json" || fail "grid: manifest folder"

# 3. Again: every point ran already, none is rerun (run.json untouched).
stamp() { stat -c %Y.%N "$out"/grid/points/*/run.json | md5sum; }
before=$(stamp)
cp "$csv" "$out/grid.csv"
sleep 1
sweeps "$scn" "${grid[@]}" --jobs 2 --checkpoint-every 0.05s --out "$out/grid"
[ "$rc" -eq 0 ] || fail "rerun: exit $rc: $msg"
grep -qF "4 of 4 points ran already" <<<"$msg" || fail "rerun: $msg"
[ "$(stamp)" = "$before" ] || fail "rerun: a point ran again"

# 4. An interrupted point (its run.json says so; its checkpoints are there) is resumed, and
# ends in the same metrics (a resumed run is the same, bit for bit: docs/checkpoint.md).
p1="$out/grid/points/scenario.duration=0.2_scenario.output_interval=0.05"
sed -i 's/"exit_status": "success"/"exit_status": "interrupted"/' "$p1/run.json"
sweeps "$scn" "${grid[@]}" --jobs 2 --checkpoint-every 0.05s --out "$out/grid"
[ "$rc" -eq 0 ] || fail "resume: exit $rc: $msg"
grep -qF "3 of 4 points ran already" <<<"$msg" && grep -qF "resumed: success" <<<"$msg" ||
  fail "resume: $msg"
grep -q '"exit_status": "success"' "$p1/run.json" || fail "resume: $(cat "$p1/run.json")"
cut -d, -f1-6,8- "$csv" >"$out/a" && cut -d, -f1-6,8- "$out/grid.csv" >"$out/b"
# Column 7, wall_time_s, differs; every other column is the same.
diff "$out/a" "$out/b" >/dev/null || fail "resume: metrics differ: $(diff "$out/a" "$out/b")"

# 5. A failing point ("error": particle 1 leaves the box, exit 3) is recorded; the other
# finishes; the sweep exits 5.
sweeps "$scn" --vary domain.on_exit=remove,error --jobs 2 --out "$out/fail" -q
[ "$rc" -eq 5 ] || fail "failing point: exit $rc: $msg"
[ "$(column "$out/fail/sweep.csv" status | tr '\n' ' ')" = "success numerical failure " ] ||
  fail "failing point: $(cat "$out/fail/sweep.csv")"
[ "$(column "$out/fail/sweep.csv" exit_code | tr '\n' ' ')" = "0 3 " ] || fail "failing point: codes"
grep -qF "left the domain" "$out/fail/sweep.csv" || fail "failing point: no message"
# Again: the failed point is not rerun (it would fail the same way), but with --retry-failed.
sweeps "$scn" --vary domain.on_exit=remove,error --jobs 2 --out "$out/fail"
[ "$rc" -eq 5 ] && grep -qF "2 of 2 points ran already" <<<"$msg" || fail "failed again: $msg"
sweeps "$scn" --vary domain.on_exit=remove,error --jobs 2 --out "$out/fail" --retry-failed
[ "$rc" -eq 5 ] && grep -qF "1 of 2 points ran already" <<<"$msg" &&
  grep -qF "point 1 (domain.on_exit=error): numerical failure (exit 3)" <<<"$msg" ||
  fail "--retry-failed: $msg"
# --zip pairs the lists: two points, not four.
sweeps "$scn" --set domain.on_exit=remove --zip --vary scenario.duration=0.05,0.1 \
  --vary scenario.output_interval=0.05,0.1 --out "$out/zip" -q
[ "$rc" -eq 0 ] && [ "$(wc -l <"$out/zip/sweep.csv")" -eq 3 ] || fail "zip: exit $rc: $msg"
[ "$(column "$out/zip/sweep.csv" scenario.output_interval | tr '\n' ' ')" = "0.05 0.1 " ] ||
  fail "zip: $(cat "$out/zip/sweep.csv")"

# 6. Another sweep into the grid's folder is refused.
sweeps "$scn" --vary scenario.duration=0.1,0.3 --out "$out/grid" -q
[ "$rc" -eq 2 ] && grep -qF "holds another sweep" <<<"$msg" || fail "other sweep: exit $rc: $msg"

# 7. --emit, the points by hand (as the Slurm array would), --collect: the local metrics.
sweeps "$scn" "${grid[@]}" --emit "$out/emit" -q
[ "$rc" -eq 0 ] || fail "emit: exit $rc: $msg"
grep -q '^#SBATCH --array=0-3$' "$out/emit/sweep.slurm" || fail "emit: $(cat "$out/emit/sweep.slurm")"
[ "$(ls "$out"/emit/points/*/scenario.toml | wc -l)" -eq 4 ] || fail "emit: scenarios"
grep -q '^duration = 0.2$' "$out/emit/points/scenario.duration=0.2_scenario.output_interval=0.1/scenario.toml" ||
  fail "emit: resolved scenario"
sweeps --collect "$out/emit" -q
[ "$rc" -eq 5 ] && [ "$(column "$out/emit/sweep.csv" status | sort -u)" = "not run" ] ||
  fail "collect before: exit $rc: $(cat "$out/emit/sweep.csv")"
for i in 0 1 2 3; do
  SLURM_ARRAY_TASK_ID=$i ELECTRODEM="$bin" bash "$out/emit/sweep.slurm" || fail "task $i"
done
SLURM_ARRAY_TASK_ID=0 ELECTRODEM="$bin" bash "$out/emit/sweep.slurm" | grep "ran already" >/dev/null ||
  fail "task 0 again"
sweeps --collect "$out/emit" -q
[ "$rc" -eq 0 ] || fail "collect: exit $rc: $msg"
# The same columns and metrics as the local sweep but wall_time_s (column 7) and the scenario.
cut -d, -f1-6,8- "$out/emit/sweep.csv" >"$out/c"
diff "$out/a" "$out/c" >/dev/null || fail "collect: differs: $(diff "$out/a" "$out/c")"
[ -s "$out/emit/plots/deposit.footprint_area_m2_map.png" ] || fail "collect: no heat map"
# --metric chooses the plots, here too.
sweeps --collect "$out/emit" -q --metric steps
[ "$rc" -eq 0 ] && [ "$(ls "$out/emit/plots" | grep -c '^steps_')" -eq 3 ] ||
  fail "collect --metric steps: exit $rc: $(ls "$out/emit/plots")"
# 7b. The emitted script as Slurm runs it, with a stand-in for sbatch: a copy of the script in
# a spool folder (so the script's own folder is not the sweep's), run once per array task with
# SLURM_ARRAY_TASK_ID, SLURM_CPUS_PER_TASK and SLURM_SUBMIT_DIR, in a sweep folder moved after
# --emit, without ELECTRODEM or ELECTRODEM_SWEEP_DIR: the points run where the folder is now,
# on the threads Slurm gave; --collect counts them.
sweeps "$scn" --vary scenario.duration=0.02,0.03 --emit "$out/slurm_emit" -q \
  --sbatch="--time=00:10:00 --cpus-per-task=1" --sbatch=--partition=short
[ "$rc" -eq 0 ] || fail "emit --sbatch: exit $rc: $msg"
for line in '--time=00:10:00' '--cpus-per-task=1' '--partition=short'; do
  grep -qx -- "#SBATCH $line" "$out/slurm_emit/sweep.slurm" || fail "no #SBATCH $line"
done
sweeps "$scn" --vary scenario.duration=0.02,0.03 --emit "$out/slurm_bad" -q --sbatch='time=1;rm'
[ "$rc" -eq 2 ] && grep -qF "is not an sbatch option" <<<"$msg" || fail "bad --sbatch: $rc $msg"
rm -rf "$out/slurm_moved" && mv "$out/slurm_emit" "$out/slurm_moved"
mkdir -p "$out/fakebin" "$out/spool"
cat >"$out/fakebin/sbatch" <<'SH'
#!/usr/bin/env bash
set -euo pipefail
range=$(sed -n 's/^#SBATCH --array=\([0-9]*\)-\([0-9]*\)$/\1 \2/p' "$1")
cpus=$(sed -n 's/^#SBATCH --cpus-per-task=\([0-9]*\)$/\1/p' "$1")
cp "$1" "$SPOOL/slurm_script"
for i in $(seq $range); do
  SLURM_ARRAY_TASK_ID=$i SLURM_CPUS_PER_TASK="${cpus:-1}" SLURM_SUBMIT_DIR="$PWD" \
    bash "$SPOOL/slurm_script"
done
SH
chmod +x "$out/fakebin/sbatch"
(cd "$out/slurm_moved" && env -u ELECTRODEM -u ELECTRODEM_SWEEP_DIR -u OMP_NUM_THREADS \
  SPOOL="$out/spool" PATH="$out/fakebin:$PATH" sbatch sweep.slurm) || fail "fake sbatch"
for p in "$out"/slurm_moved/points/*/; do
  grep -qF '"exit_status": "success"' "$p/run.json" || fail "$p: $(cat "$p/run.log")"
  grep -qF '"threads": {"count": 1' "$p/run.json" || fail "$p: not on SLURM_CPUS_PER_TASK threads"
done
set +e
msg=$("$bin" sweep --collect "$out/slurm_moved" 2>&1 >/dev/null)
rc=$?
set -e
[ "$rc" -eq 0 ] && grep -qF "collected 2 points into $out/slurm_moved/sweep.csv: 2 finished" <<<"$msg" ||
  fail "collect of the Slurm run: exit $rc: $msg"
# --collect checks every point against the manifest; each edit below is refused (exit 2)
# naming the point, the key and both values. A two-point sweep, its tasks run by hand.
sweeps "$scn" --set domain.on_exit=remove --set scenario.duration=0.1 \
  --vary scenario.output_interval=0.04,0.05 --emit "$out/ed" -q
for i in 0 1; do SLURM_ARRAY_TASK_ID=$i ELECTRODEM="$bin" bash "$out/ed/sweep.slurm" || fail "ed $i"; done
sweeps --collect "$out/ed" -q
[ "$rc" -eq 0 ] || fail "collect ed: exit $rc: $msg"
# edited COPY SED WHAT: --collect of a copy of the sweep whose sweep.json SED edited must refuse
# it, its message holding WHAT.
edited() {
  rm -rf "$out/ed2" && cp -r "$out/ed" "$out/ed2"
  [ -z "$2" ] || sed -i "$2" "$out/ed2/sweep.json"
  [ -z "${4:-}" ] || eval "$4"
  sweeps --collect "$out/ed2" -q
  [ "$rc" -eq 2 ] && grep -qF -- "$3" <<<"$msg" || fail "$1: exit $rc: $msg"
}
# The value of a point in the manifest (its list and the point; not its folder).
edited "manifest value" 's/"0.04"/"0.08"/g' "sweep point 0 (scenario.output_interval=0.08): $out/ed2/points/scenario.output_interval=0.04/scenario.resolved.toml (the scenario its run used) has scenario.output_interval = 0.04, but $out/ed2/sweep.json says scenario.output_interval = 0.08"
# The list only, and a list that a sweep refuses.
edited "manifest list" '0,/"0.04"/s//"0.08"/' "point 0 has scenario.output_interval = 0.04, its --vary lists give 0.08"
edited "manifest list, a value twice" '0,/"0.04"/s//"0.05"/' "--vary scenario.output_interval=0.05,0.05: the value 0.05 is given twice"
# A point's scenario.toml edited before its task ran: its run used 0.025.
p1="$out/ed2/points/scenario.output_interval=0.05"
edited "point scenario" "" "sweep point 1 (scenario.output_interval=0.05): $p1/scenario.resolved.toml (the scenario its run used) has scenario.output_interval = 0.025, but $out/ed2/sweep.json says scenario.output_interval = 0.05" \
  'find "$p1" -mindepth 1 ! -name scenario.toml -exec rm -rf {} +
   sed -i "s/^output_interval = 0.05$/output_interval = 0.025/" "$p1/scenario.toml"
   SLURM_ARRAY_TASK_ID=1 ELECTRODEM="$bin" ELECTRODEM_SWEEP_DIR="$out/ed2" bash "$out/ed2/sweep.slurm"'
# A key the sweep neither varies nor sets, in a task's scenario.toml.
edited "other key" "" "$p1/scenario.toml (the scenario its Slurm task runs) is not the scenario the sweep made for this point" \
  'sed -i "s/^g = .*$/g = [0.0, 0.0, -1.0]/" "$p1/scenario.toml"'
# 8. SIGINT to the sweep: forwarded to the running points (long ones: 100 s of simulated time),
# which checkpoint and stop; the sweep starts no other, writes sweep.csv and exits 130 at once.
long=(--set domain.on_exit=remove --set scenario.duration=100 --vary scenario.seed=1,2,3
      --jobs 2 --out "$out/int")
set +e
"$bin" sweep "$scn" "${long[@]}" 2>"$out/int.err" &
pid=$!
sleep 1.5
kill -INT "$pid"
timeout 30 tail --pid="$pid" -f /dev/null || kill -KILL "$pid"
wait "$pid"
rc=$?
set -e
[ "$rc" -eq 130 ] || fail "SIGINT: exit $rc: $(cat "$out/int.err")"
[ "$(column "$out/int/sweep.csv" status | tr '\n' ' ')" = "interrupted interrupted not run " ] ||
  fail "SIGINT: $(cat "$out/int/sweep.csv")"

# 9. kill -9 of the sweep in the middle of its points (two at once): they end with it (no run
# is left holding a folder), and an immediate rerun resumes them from their checkpoints, to
# the sweep.csv of an uninterrupted sweep (but the wall times). Kills at a few moments.
k9=(--set domain.on_exit=remove --set scenario.duration=0.4 --vary scenario.seed=1,2 --jobs 2
    --checkpoint-every 0.02s -q)
sweeps "$scn" "${k9[@]}" --out "$out/k9"
[ "$rc" -eq 0 ] || fail "kill -9 reference: exit $rc: $msg"
# Column 6, wall_time_s, differs.
cut -d, -f1-5,7- "$out/k9/sweep.csv" >"$out/k9.csv"
killed=0
for delay in 0 0.05 0.1; do
  d="$out/k9_$delay"
  "$bin" sweep "$scn" "${k9[@]}" --out "$d" 2>/dev/null &
  pid=$!
  for _ in $(seq 300); do # until both points have a checkpoint
    n=0
    for c in "$d"/points/*/checkpoints; do
      ! compgen -G "$c/checkpoint_*.edc" >/dev/null || n=$((n + 1))
    done
    [ "$n" -lt 2 ] || break
    sleep 0.01
  done
  sleep "$delay"
  if ! kill -KILL "$pid" 2>/dev/null; then # a machine fast enough to end the sweep first
    wait "$pid" || true
    continue
  fi
  killed=$((killed + 1))
  wait "$pid" 2>/dev/null || true
  sleep 0.2
  ! pgrep -f -- "$d/points/" >/dev/null ||
    fail "kill -9 (+$delay s): a point's run outlived the sweep: $(pgrep -af -- "$d/points/")"
  sweeps "$scn" "${k9[@]}" --out "$d"
  [ "$rc" -eq 0 ] || fail "kill -9 (+$delay s), rerun: exit $rc: $msg: $(cat "$d/sweep.csv")"
  cut -d, -f1-5,7- "$d/sweep.csv" >"$out/k9_rerun.csv"
  diff "$out/k9.csv" "$out/k9_rerun.csv" >/dev/null ||
    fail "kill -9 (+$delay s): sweep.csv differs: $(diff "$out/k9.csv" "$out/k9_rerun.csv")"
done
[ "$killed" -gt 0 ] || fail "kill -9: every sweep ended before it was killed"
# A point whose folder another process holds a moment longer (as a run that is ending): the
# sweep waits for it, then resumes it.
if command -v flock >/dev/null; then
  d="$out/k9_0"
  p0="$d/points/scenario.seed=1"
  sed -i 's/"exit_status": "success"/"exit_status": "interrupted"/' "$p0/run.json"
  flock "$p0/.electrodem.lock" sleep 1 &
  holder=$!
  sleep 0.2
  sweeps "$scn" "${k9[@]}" --out "$d"
  wait "$holder"
  [ "$rc" -eq 0 ] || fail "held folder: exit $rc: $msg"
  grep -q '"exit_status": "success"' "$p0/run.json" || fail "held folder: not resumed"
fi
# 10. Off a terminal the progress is a line every --progress-every seconds (as run's): it counts
# points (a running point is never done) with the ETA from the rates measured, "ETA unknown"
# until there is one; a bad value is refused naming it.
sweeps "$scn" --vary scenario.duration=0.1 --progress-every -1 --out "$out/bad" -q
[ "$rc" -eq 2 ] && grep -qF -- "--progress-every" <<<"$msg" && grep -qF -- "-1" <<<"$msg" ||
  fail "bad --progress-every: exit $rc: $msg"
set +e
"$bin" sweep "$scn" --set domain.on_exit=remove --vary scenario.duration=100 \
  --progress-every 0.2 --out "$out/progress" 2>"$out/progress.err" &
pid=$!
for _ in $(seq 150); do # until a line has an ETA
  grep -q "progress.*ETA [0-9]" "$out/progress.err" && break
  sleep 0.1
done
kill -INT "$pid"
wait "$pid"
rc=$?
set -e
[ "$rc" -eq 130 ] || fail "progress lines: exit $rc: $(cat "$out/progress.err")"
lines=$(grep "^electrodem: sweep: progress " "$out/progress.err") || fail "progress: no lines"
head -1 <<<"$lines" | grep -q "0 of 1 points finished (0 failed), 1 running.*ETA unknown$" ||
  fail "progress: first line: $lines"
grep -q "progress [0-9.]*%: 0 of 1 points finished (0 failed), 1 running (at [0-9]*%), wall [0-9.]* s, ETA [0-9.]* \(s\|min\|h\)$" <<<"$lines" ||
  fail "progress: no line with an ETA: $lines"
! grep -q "progress 100" <<<"$lines" || fail "progress: 100% while the point ran: $lines"
sweeps "$scn" --set domain.on_exit=remove --vary scenario.duration=0.05 --progress-every 0 \
  --out "$out/progress0"
[ "$rc" -eq 0 ] && ! grep -q "sweep: progress " <<<"$msg" || fail "--progress-every 0: exit $rc: $msg"
echo "sweep: all checks passed"
