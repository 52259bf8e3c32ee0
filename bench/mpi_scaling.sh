#!/usr/bin/env bash
# Strong scaling of a distributed run on this machine (BENCHMARKS.md "MPI"): each workload
# of bench/mpi_scaling.cpp on one process (1 and 2 OpenMP threads, no Decomposition) and on
# 1 and 2 MPI ranks of one thread, REPS repetitions each; prints every line and a table of
# the medians (ms per step) with the speed-up over one process of one thread.
# LAMMPS=1 adds LAMMPS (Debian's lmp) on 1 and 2 MPI ranks of the same workloads in the same
# rounds (bed, impact, flight: bench/lammps/in.deposition on the states bench/compare_lammps.sh
# prepares, PREPARE=... there; Example 4 has no LAMMPS counterpart): the "Loop time" of its
# run over the steps, the same timed window as electrodem's (no set-up, no output at the end).
# Usage: bench/mpi_scaling.sh [BUILD_DIR]   (a build with -DELECTRODEM_BUILD_BENCH=ON)
# Environment: REPS=3, WORKLOADS="bed:32000:200 impact:32000:500 flight:2000:2000 example4:0:300",
#   LAMMPS=0, LAMMPS_OUT=out/compare_lammps (where the prepared states go), L_SKIN=0.1,
#   SHARED=1 or core0 (busy processes beside the runs: bench/common.sh)
set -euo pipefail
cd "$(dirname "$0")/.."
bin="${1:-build/release}/bench/electrodem_mpi_scaling"
[ -x "$bin" ] || { echo "no $bin: configure with -DELECTRODEM_BUILD_BENCH=ON and build electrodem_mpi_scaling"; exit 2; }
REPS=${REPS:-3}
WORKLOADS=${WORKLOADS:-"bed:32000:200 impact:32000:500 flight:2000:2000 example4:0:300"}
export ELECTRODEM_ROOT=$PWD
mpi=(mpiexec --allow-run-as-root --oversubscribe)
# shellcheck source=bench/common.sh
source bench/common.sh
table=$work/table
ms() { sed -n 's/.*: \([0-9.]*\) ms\/step.*/\1/p'; }
LAMMPS=${LAMMPS:-0}
LAMMPS_OUT=${LAMMPS_OUT:-out/compare_lammps}
L_SKIN=${L_SKIN:-0.1}
# The LAMMPS data file of a workload (bench/compare_lammps.sh's states), or nothing.
lammps_data() {
  case $1 in
    bed) echo "bed_$2" ;;
    impact) echo "impact_$2" ;;
    flight) echo "pack_$2" ;;
  esac
}
if [ "$LAMMPS" = 1 ]; then
  if ! command -v lmp >/dev/null; then # as bench/compare_lammps.sh does
    sudo=""
    [ "$(id -u)" -ne 0 ] && sudo=sudo
    $sudo apt-get update && $sudo env DEBIAN_FRONTEND=noninteractive apt-get install -y lammps
  fi
  prepare=""
  for w in $WORKLOADS; do
    IFS=: read -r name n _ <<<"$w"
    d=$(lammps_data "$name" "$n")
    [ -z "$d" ] || [ -f "$LAMMPS_OUT/$d/data.lmp" ] || prepare+="$d "
  done
  if [ -n "$prepare" ]; then
    echo "preparing $prepare in $LAMMPS_OUT (bench/compare_lammps.sh)"
    OUT=$LAMMPS_OUT ELECTRODEM=$PWD/${1:-build/release}/apps/electrodem PREPARE=$prepare \
      bench/compare_lammps.sh >/dev/null
  fi
fi
lammps_ms() { # LOG STEPS -> ms per step from LAMMPS's "Loop time of T on P procs for S steps"
  sed -n 's/^Loop time of \([0-9.e+-]*\) on .*/\1/p' "$1" | tail -1 | awk -v s="$2" '{printf "%.4f", 1e3 * $1 / s}'
}
header='| workload | N | steps | 1 thread | 2 threads | 1 rank | 2 ranks | 2 threads / 1 | 2 ranks / 1 | 2 ranks / 2 threads |'
[ "$LAMMPS" = 1 ] && header+=' LAMMPS 1 rank | LAMMPS 2 ranks | LAMMPS 2 / 1 |'
table_header "$header" >"$table"
for w in $WORKLOADS; do
  IFS=: read -r name n steps <<<"$w"
  declare -A t=()
  configs="t1 t2 r1 r2"
  data=""
  if [ "$LAMMPS" = 1 ] && [ -n "$(lammps_data "$name" "$n")" ]; then
    data=$LAMMPS_OUT/$(lammps_data "$name" "$n")/data.lmp
    configs+=" l1 l2"
  fi
  # The configurations alternate, one repetition each round, so that a drift of the machine
  # touches all of them alike.
  for ((rep = 0; rep < REPS; rep++)); do
    for config in $configs; do
      case $config in
        l1 | l2)
          log=$work/lammps.log
          env OMP_NUM_THREADS=1 "${mpi[@]}" -x OMP_NUM_THREADS -n "${config#l}" lmp \
            -in bench/lammps/in.deposition -log none -screen "$log" -var data "$data" \
            -var steps "$steps" -var thermo "$steps" -var pairs bench/lammps/pair.granular \
            -var by p -var bz p -var skin "$L_SKIN" >/dev/null
          v=$(lammps_ms "$log" "$steps")
          echo "LAMMPS $name N=$n ${config#l} rank(s): $v ms/step"
          t[$config]+="$v "
          continue
          ;;
        t1) cmd=(env OMP_NUM_THREADS=1 "${mpi[@]}" -x OMP_NUM_THREADS -n 1 --bind-to none "$bin" "$name" "$n" "$steps" 1 --serial) ;;
        t2) cmd=(env OMP_NUM_THREADS=2 "${mpi[@]}" -x OMP_NUM_THREADS -n 1 --bind-to none "$bin" "$name" "$n" "$steps" 1 --serial) ;;
        r1) cmd=(env OMP_NUM_THREADS=1 "${mpi[@]}" -x OMP_NUM_THREADS -n 1 "$bin" "$name" "$n" "$steps" 1) ;;
        r2) cmd=(env OMP_NUM_THREADS=1 "${mpi[@]}" -x OMP_NUM_THREADS -n 2 "$bin" "$name" "$n" "$steps" 1) ;;
      esac
      out=$("${cmd[@]}")
      echo "$out"
      t[$config]+="$(ms <<<"$out") "
      nn=$(sed -n 's/.* N=\([0-9]*\) .*/\1/p' <<<"$out" | head -1)
    done
  done
  for config in $configs; do t[$config]=$(tr ' ' '\n' <<<"${t[$config]}" | grep . | median); done
  row=$(awk -v w="$name" -v n="$nn" -v s="$steps" -v a="${t[t1]}" -v b="${t[t2]}" -v c="${t[r1]}" -v d="${t[r2]}" \
    'BEGIN {printf "| %s | %s | %s | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f |", w, n, s, a, b, c, d, a/b, a/d, b/d}')
  if [ -n "$data" ]; then
    row+=$(awk -v e="${t[l1]}" -v f="${t[l2]}" 'BEGIN {printf " %.2f | %.2f | %.2f |", e, f, e/f}')
  elif [ "$LAMMPS" = 1 ]; then
    row+=" - | - | - |"
  fi
  echo "$row" >>"$table"
  unset t
done
cat "$table"
