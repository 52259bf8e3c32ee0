#!/usr/bin/env bash
# ctest driver (label mpi): `mpirun -np N electrodem run` (docs/parallel.md "Running
# distributed"). A run spread over 2 and 3 ranks writes the files one process writes, byte for
# byte (but the wall times in run.json and the "processes" it records): the implicit
# solve of quickstart (Jacobi sweeps, Anderson mixing), velocity Verlet, a print that feeds particles and removes those that
# leave its [domain], a checkpoint written on 2 ranks resumed on 1, one of 1 resumed on 3, an
# interrupted run (SIGINT to the launcher) resumed, a
# numerical failure's kept state and diagnosis, quickstart removing the particles that leave a
# [domain] without feeds; what cannot run distributed is refused before anything is
# written. The single process runs with [neighbors] sort_every = 0, as a distributed run keeps
# its stores (a cell reordering changes the order of the force sums).
# Usage: cli_run.sh ELECTRODEM_BINARY SCENARIOS_DIR OUT_DIR MPIEXEC [MPIEXEC_FLAGS...]
set -uo pipefail
bin="$1" scenarios="$2" out="$3" mpiexec="$4"
shift 4
flags=("$@")
failures=0
fail() {
  echo "FAIL: $*"
  failures=$((failures + 1))
}
ok() { echo "ok: $*"; }
rm -rf "$out" && mkdir -p "$out"
cd "$out" || exit 1
export OMP_NUM_THREADS=1

# The files of two output folders that must be equal byte for byte.
same_outputs() { # what dirA dirB files...
  local what=$1 a=$2 b=$3
  shift 3
  for f in "$@"; do
    if [ ! -f "$a/$f" ] || [ ! -f "$b/$f" ]; then
      fail "$what: $f missing ($a or $b)"
    elif ! cmp -s "$a/$f" "$b/$f"; then
      fail "$what: $f differs from one process's ($(cmp "$a/$f" "$b/$f" 2>&1 | head -1))"
    fi
  done
}

serial() { "$bin" run -q "$@" >/dev/null 2>serial.err || fail "one process: $* (exit $?): $(cat serial.err)"; }
ranks() { # N args...
  local n=$1
  shift
  timeout 300 "$mpiexec" -n "$n" "${flags[@]}" "$bin" run -q "$@" >mpi.out 2>mpi.err
}

base=(--set neighbors.sort_every=0)
quick=("${base[@]}") # the scenarios' implicit scheme: Jacobi sweeps with Anderson mixing
files=(final.csv timeseries.csv deposit.csv impacts.csv clusters.csv height_map.csv
  frames/frame_0000.vtp frames/frame_0005.vtp frames/frame_0010.vtp frames.pvd)

# 1. The implicit scheme (Jacobi sweeps, Anderson mixing) and velocity Verlet on quickstart.
serial "$scenarios/quickstart.toml" "${quick[@]}" --out q1
# With a magnetic field: the Boris rotation of velocity Verlet, per particle on every rank.
verlet=(--set integrator.scheme=verlet --set integrator.dt=2e-4 --set scenario.duration=0.2
  --set "electric.B=[0.0, 0.0, 0.5]")
serial "$scenarios/quickstart.toml" "${base[@]}" "${verlet[@]}" --out v1
for n in 2 3; do
  if ranks "$n" "$scenarios/quickstart.toml" "${quick[@]}" --out "q$n"; then
    same_outputs "quickstart (implicit) on $n ranks" q1 "q$n" "${files[@]}"
    grep -q "\"processes\": $n" "q$n/run.json" || fail "quickstart on $n ranks: run.json lacks \"processes\": $n"
  else
    fail "quickstart on $n ranks: exit $?: $(cat mpi.err)"
  fi
  if ranks "$n" "$scenarios/quickstart.toml" "${base[@]}" "${verlet[@]}" --out "v$n"; then
    same_outputs "quickstart (Verlet) on $n ranks" v1 "v$n" final.csv timeseries.csv deposit.csv
  else
    fail "quickstart (Verlet) on $n ranks: exit $?: $(cat mpi.err)"
  fi
done
[ "$failures" -eq 0 ] && ok "quickstart, implicit and Verlet, on 2 and 3 ranks: the same files"

# 2. A print: particles fed from a moving nozzle (the first ones while no rank holds any),
#    and removed when they leave the [domain].
before=$failures
serial "$scenarios/print_line.toml" "${quick[@]}" --out p1
grep -q '"lost": [1-9]' p1/run.json || fail "print_line: no particle left the domain (the case is not tested)"
for n in 2 3; do
  if ranks "$n" "$scenarios/print_line.toml" "${quick[@]}" --out "p$n"; then
    same_outputs "print_line on $n ranks" p1 "p$n" final.csv timeseries.csv deposit.csv impacts.csv \
      line.csv frames/frame_0004.vtp frames/frame_0008.vtp
    diff <(grep '"lost' p1/run.json) <(grep '"lost' "p$n/run.json") >/dev/null ||
      fail "print_line on $n ranks: the lost particles differ from one process's"
  else
    fail "print_line on $n ranks: exit $?: $(cat mpi.err)"
  fi
done
[ "$failures" -eq "$before" ] && ok "print_line (feeds, removal) on 2 and 3 ranks: the same files"

# 2b. A fresh run starts disjoint: each rank builds the System of its share of the particles
#     alone (contiguous blocks of ids) and the first placement sends them to their owners;
#     but pairs bonded from the first step (overlapping above eps_crit) across two shares
#     would be lost, so such a scenario starts with every rank building all of them.
#     Particles 1 and 2 are bonded and in different shares on 2 ranks.
before=$failures
cat >bonded.toml <<'EOF_TOML'
[scenario]
name = "bonded_across_shares"
duration = 0.05
output_interval = 0.01
[[species]]
name = "binder"
density = 2000.0
[particles]
allow_overlap = true
[[particles.inline]]
position = [0.0, -1.0, 0.0]
radius = 0.1
species = "binder"
[[particles.inline]]
position = [0.0, -0.07, 0.0]
velocity = [0.0, -2.0, 0.0]
radius = 0.1
species = "binder"
[[particles.inline]]
position = [0.0, 0.07, 0.0]
velocity = [0.0, 2.0, 0.0]
radius = 0.1
species = "binder"
[[particles.inline]]
position = [0.0, 1.0, 0.0]
radius = 0.1
species = "binder"
EOF_TOML
serial bonded.toml "${base[@]}" --out b1
if ranks 2 bonded.toml "${base[@]}" --out b2 --log b2.log; then
  same_outputs "particles bonded across the start shares on 2 ranks" b1 b2 final.csv timeseries.csv
  grep -q "built the System of all 4 particles (particles bonded from the first step" b2.log ||
    fail "bonded across the shares: the start is not the replicated one: $(grep 'distributed start' b2.log)"
else
  fail "bonded across the shares on 2 ranks: exit $?: $(cat mpi.err)"
fi
if ranks 3 "$scenarios/quickstart.toml" "${quick[@]}" --out q3s --log q3s.log; then
  grep -q "each of the 3 processes built the System of its share of the 44 particles" q3s.log ||
    fail "quickstart on 3 ranks did not start disjoint: $(grep 'distributed start' q3s.log)"
else
  fail "quickstart on 3 ranks with a log: exit $?: $(cat mpi.err)"
fi
[ "$failures" -eq "$before" ] && ok "disjoint start, and the whole start where a bond crosses the shares"

# 3. Checkpoints move between rank counts: one written on 2 ranks (in pieces, one per rank)
#    resumes on 1 and on 3, one written by one process resumes on 3, each to one process's
#    final state (a resume of a finished folder continues from its newest checkpoint, t =
#    0.45 s).
before=$failures
if ranks 2 "$scenarios/quickstart.toml" "${quick[@]}" --checkpoint-every 0.15s --out c2; then
  mains=$(compgen -G "c2/checkpoints/checkpoint_*.edc" | wc -l)
  pieces=$(compgen -G "c2/checkpoints/checkpoint_*.edc.piece-*" | wc -l)
  [ "$mains" -eq 2 ] && [ "$pieces" -eq 4 ] ||
    fail "checkpoints of 2 ranks: $mains checkpoints and $pieces pieces (2 kept, a piece per rank each)"
  cp -r c2 c2b
  cp -r c2 c2c
  serial --resume c2
  same_outputs "checkpoint of 2 ranks resumed by one process" q1 c2 final.csv timeseries.csv
  if ranks 3 --resume c2b; then
    same_outputs "checkpoint of 2 ranks resumed on 3" q1 c2b final.csv timeseries.csv
  else
    fail "resume of 2 ranks' checkpoint on 3 ranks: exit $?: $(cat mpi.err)"
  fi
  # The pieces are the run's outputs: --overwrite removes them with the rest.
  serial "$scenarios/quickstart.toml" "${quick[@]}" --out c2b --overwrite
  ! compgen -G "c2b/checkpoints/*.piece-*" >/dev/null || fail "--overwrite left the pieces of checkpoints"
  # A piece gone: the newest checkpoint is refused, naming the piece, and the older one used.
  newest=$(compgen -G "c2c/checkpoints/checkpoint_*.edc" | sort | tail -1)
  rm "$newest.piece-1"
  "$bin" run -q --resume c2c >/dev/null 2>serial.err || fail "resume with a piece gone: exit $?: $(cat serial.err)"
  grep -q "$newest.piece-1: cannot open" serial.err || fail "a piece gone: the warning does not name it: $(cat serial.err)"
  same_outputs "a piece gone, the older checkpoint resumed" q1 c2c final.csv timeseries.csv
else
  fail "quickstart on 2 ranks with checkpoints: exit $?: $(cat mpi.err)"
fi
serial "$scenarios/quickstart.toml" "${quick[@]}" --checkpoint-every 0.15s --out c1
if ranks 3 --resume c1; then
  same_outputs "checkpoint of one process resumed on 3 ranks" q1 c1 final.csv timeseries.csv
else
  fail "resume on 3 ranks: exit $?: $(cat mpi.err)"
fi
[ "$failures" -eq "$before" ] && ok "checkpoints: 2 ranks (in pieces) -> 1 and 3, 1 -> 3 ranks, one process's final state"

# 3b. Interrupted: a SIGTERM to the ranks ends the run after its step with its outputs and a
#     checkpoint, as one process does; resumed on 2 ranks it ends where one uninterrupted
#     process ends. The ranks are signalled themselves: Open MPI's mpirun, signalled, passes a
#     SIGTERM on after 1 s and kills 1 s later (docs/parallel.md, "Interrupting"), and on a
#     loaded machine the step and the checkpoint can take longer than that.
before=$failures
ex4=("${base[@]}" --set scenario.duration=0.3)
serial "$scenarios/example4_field_ionization.toml" "${ex4[@]}" --out x1
timeout 300 "$mpiexec" -n 2 "${flags[@]}" "$bin" run -q "$scenarios/example4_field_ionization.toml" \
  "${ex4[@]}" --out x2 >/dev/null 2>x2.err &
launcher=$!
for _ in $(seq 100); do [ -s x2/timeseries.csv ] && [ "$(wc -l <x2/timeseries.csv)" -gt 50 ] && break; sleep 0.1; done
# timeout -> mpiexec -> the ranks
mapfile -t rankpids < <(pgrep -P "$(pgrep -P "$launcher" | head -1)")
[ "${#rankpids[@]}" -eq 2 ] || fail "interrupted on 2 ranks: found ${#rankpids[@]} rank processes"
kill -TERM "${rankpids[@]}"
wait "$launcher"
grep -q '"exit_status": "interrupted"' x2/run.json 2>/dev/null || fail "interrupted on 2 ranks: run.json does not say so: $(tail -3 x2.err)"
compgen -G "x2/checkpoints/checkpoint_*.edc" >/dev/null || fail "interrupted on 2 ranks: no checkpoint"
ranks 2 --resume x2 || fail "resume of the interrupted run on 2 ranks: exit $?: $(cat mpi.err)"
same_outputs "interrupted on 2 ranks, resumed on 2" x1 x2 final.csv timeseries.csv
# The balance of the resumed part: one row per placement or check, both ranks' busy time and owned
# particles (every particle owned once), Zoltan called where the imbalance passed 1.03.
[ ! -e x1/balance.csv ] || fail "one process wrote balance.csv"
head -1 x2/balance.csv | grep -qx 'first_step,steps,t,imbalance,placements,partitioned,busy_ms_per_step_0,busy_ms_per_step_1,owned_0,owned_1,share_0,share_1' ||
  fail "balance.csv on 2 ranks: header $(head -1 x2/balance.csv 2>&1)"
n=$(($(wc -l <x1/final.csv) - 1))
awk -F, -v n="$n" 'NR > 1 { rows++; if ($9 + $10 != n || $7 < 0 || $8 < 0 || $4 < 1 || $6 > $5 || ($6 == 1 && $4 < 1.0299) || ($6 == 0 && $4 > 1.0301)) bad++ }
  END { exit !(rows > 0 && bad == 0) }' x2/balance.csv || fail "balance.csv on 2 ranks: rows $(head -4 x2/balance.csv)"
[ "$failures" -eq "$before" ] && ok "interrupted on 2 ranks: outputs and a checkpoint kept; resumed to one process's state"

# 4. A numerical failure, found on the whole state by rank 0 (a particle leaves a [domain]
#    with on_exit = "error"): exit 3, one report, and the kept state (final.csv, the series up
#    to it) and the diagnosis are one process's.
before=$failures
leave=(--set 'domain.lo=[-1.9,-5.0,-5.0]' --set 'domain.hi=[5.0,5.0,5.0]' --set 'domain.on_exit="error"')
"$bin" run -q "$scenarios/quickstart.toml" "${quick[@]}" "${leave[@]}" --out f1 >/dev/null 2>&1
rc1=$?
ranks 2 "$scenarios/quickstart.toml" "${quick[@]}" "${leave[@]}" --out f2
rc2=$?
[ "$rc1" -eq 3 ] || fail "numerical failure, one process: exit $rc1, expected 3"
[ "$rc2" -eq 3 ] || fail "numerical failure on 2 ranks: exit $rc2, expected 3: $(tail -3 mpi.err)"
[ "$(grep -c 'numerical failure:' mpi.err)" -eq 1 ] ||
  fail "numerical failure on 2 ranks: not reported exactly once: $(cat mpi.err)"
same_outputs "numerical failure on 2 ranks" f1 f2 final.csv timeseries.csv
diff <(grep '"message"' f1/run.json | sed 's|f1\b|DIR|g') <(grep '"message"' f2/run.json | sed 's|f2\b|DIR|g') >/dev/null ||
  fail "numerical failure on 2 ranks: the diagnosis differs from one process's"
[ "$failures" -eq "$before" ] && ok "numerical failure on 2 ranks: exit 3, one report, one process's kept state"

# 4b. A [domain] without feeds: the steps with every particle inside are reduced over the
#     ranks (no gather), the ones where a particle left it gather the whole state and remove
#     it as one process does: the same files, the same lost count.
before=$failures
gone=(--set 'domain.lo=[-1.9,-5.0,-5.0]' --set 'domain.hi=[5.0,5.0,5.0]' --set 'domain.on_exit="remove"')
serial "$scenarios/quickstart.toml" "${quick[@]}" "${gone[@]}" --out d1
grep -q '"lost": [1-9]' d1/run.json || fail "quickstart with removal: no particle left the domain (the case is not tested)"
if ranks 2 "$scenarios/quickstart.toml" "${quick[@]}" "${gone[@]}" --out d2; then
  same_outputs "quickstart with removal on 2 ranks" d1 d2 final.csv timeseries.csv impacts.csv deposit.csv
  diff <(grep '"lost' d1/run.json) <(grep '"lost' d2/run.json) >/dev/null ||
    fail "quickstart with removal on 2 ranks: the lost counts differ from one process's"
else
  fail "quickstart with removal on 2 ranks: exit $?: $(cat mpi.err)"
fi
[ "$failures" -eq "$before" ] && ok "a [domain] without feeds on 2 ranks: one process's files and losses"

# 5. Refused before anything is written, once, naming the key: what runs only on one process.
before=$failures
for bad in "integrator.ordering=\"gauss_seidel\"" "integrator.ordering=\"coloured\""; do
  ranks 2 "$scenarios/quickstart.toml" --set neighbors.sort_every=0 --set "$bad" --out refused
  rc=$?
  key=${bad%%=*}
  [ "$rc" -eq 2 ] || fail "$bad on 2 ranks: exit $rc, expected 2: $(cat mpi.err)"
  grep -q "\[integrator\] ${key#integrator.}" mpi.err || fail "$bad on 2 ranks: the message does not name the key: $(cat mpi.err)"
  [ "$(grep -c 'under MPI' mpi.err)" -eq 1 ] || fail "$bad on 2 ranks: not reported exactly once: $(cat mpi.err)"
  [ ! -e refused ] || fail "$bad on 2 ranks: the refused run wrote its folder"
  rm -rf refused
done
# The Coulomb sum over all charges needs every particle on every rank.
ranks 2 "$scenarios/quickstart.toml" --set neighbors.sort_every=0 --set coulomb.enabled=true --out refused
rc=$?
[ "$rc" -eq 2 ] || fail "coulomb.enabled=true on 2 ranks: exit $rc, expected 2: $(cat mpi.err)"
grep -q "\[coulomb\] enabled" mpi.err || fail "coulomb on 2 ranks: the message does not name the key: $(cat mpi.err)"
[ ! -e refused ] || fail "coulomb on 2 ranks: the refused run wrote its folder"
rm -rf refused
# Charging changes charges that other ranks' copies do not see.
ranks 2 "$scenarios/quickstart.toml" --set neighbors.sort_every=0 --set charging.field=true --out refused
rc=$?
[ "$rc" -eq 2 ] || fail "charging.field=true on 2 ranks: exit $rc, expected 2: $(cat mpi.err)"
grep -q "\[charging\] field" mpi.err || fail "charging on 2 ranks: the message does not name the key: $(cat mpi.err)"
[ ! -e refused ] || fail "charging on 2 ranks: the refused run wrote its folder"
rm -rf refused
[ "$failures" -eq "$before" ] && ok "refusals on 2 ranks: exit 2, once, naming the key, nothing written"

# 6. sweep --emit --ranks 2: each point's task starts an mpirun of 2 ranks (here the test's
#    launcher, through ELECTRODEM_MPIRUN) and ends as one process does.
before=$failures
"$bin" sweep "$scenarios/quickstart.toml" --vary scenario.duration=0.1,0.2 "${base[@]}" \
  --ranks 2 --emit emitted -q 2>sweep.err || fail "sweep --emit --ranks 2: exit $?: $(cat sweep.err)"
grep -q '^#SBATCH --ntasks=2$' emitted/sweep.slurm || fail "sweep --emit --ranks 2: no #SBATCH --ntasks=2"
grep -q '^export OMPI_MCA_odls_base_sigkill_timeout=' emitted/sweep.slurm ||
  fail "sweep --emit --ranks 2: the script leaves Open MPI's 2 s between SIGTERM and SIGKILL"
point=$(find emitted/points -mindepth 1 -maxdepth 1 -type d | sort | head -1)
ELECTRODEM_MPIRUN="$mpiexec ${flags[*]} -np 2" SLURM_ARRAY_TASK_ID=0 timeout 300 bash emitted/sweep.slurm ||
  fail "sweep.slurm task 0 on 2 ranks: exit $?: $(tail -5 "$point/run.log")"
grep -q '"processes": 2' "$point/run.json" 2>/dev/null || fail "sweep.slurm task 0: run.json lacks \"processes\": 2"
serial "$point/scenario.toml" --out point1
same_outputs "sweep point on 2 ranks" point1 "$point" final.csv timeseries.csv
"$bin" sweep "$scenarios/quickstart.toml" --vary scenario.duration=0.1,0.2 --ranks 2 --out local -q 2>sweep.err
rc=$?
[ "$rc" -eq 2 ] && grep -q -- "--ranks with --emit" sweep.err || fail "sweep --ranks without --emit: exit $rc: $(cat sweep.err)"
[ "$failures" -eq "$before" ] && ok "sweep --emit --ranks 2: the task runs on 2 ranks, one process's result"

[ "$failures" -eq 0 ] || {
  echo "$failures failure(s)"
  exit 1
}
echo "all passed"
