#!/usr/bin/env bash
# Strong scaling of a distributed run on this machine (BENCHMARKS.md "MPI"): each workload
# of bench/mpi_scaling.cpp on one process (1 and 2 OpenMP threads, no Decomposition) and on
# 1 and 2 MPI ranks of one thread, REPS repetitions each; prints every line and a table of
# the medians (ms per step) with the speed-up over one process of one thread.
# Usage: bench/mpi_scaling.sh [BUILD_DIR]   (a build with -DELECTRODEM_BUILD_BENCH=ON)
# Environment: REPS=3, WORKLOADS="bed:32000:200 impact:32000:500 flight:2000:2000 example4:0:300"
set -euo pipefail
cd "$(dirname "$0")/.."
bin="${1:-build/release}/bench/electrodem_mpi_scaling"
[ -x "$bin" ] || { echo "no $bin: configure with -DELECTRODEM_BUILD_BENCH=ON and build electrodem_mpi_scaling"; exit 2; }
REPS=${REPS:-3}
WORKLOADS=${WORKLOADS:-"bed:32000:200 impact:32000:500 flight:2000:2000 example4:0:300"}
export ELECTRODEM_ROOT=$PWD
mpi=(mpiexec --allow-run-as-root --oversubscribe)
table=$(mktemp)
trap 'rm -f "$table"' EXIT
median() { sort -g | awk '{v[NR]=$1} END {print (NR % 2) ? v[(NR+1)/2] : (v[NR/2]+v[NR/2+1])/2}'; }
ms() { sed -n 's/.*: \([0-9.]*\) ms\/step.*/\1/p'; }
printf '| workload | N | steps | 1 thread | 2 threads | 1 rank | 2 ranks | 2 threads / 1 | 2 ranks / 1 | 2 ranks / 2 threads |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n' >"$table"
for w in $WORKLOADS; do
  IFS=: read -r name n steps <<<"$w"
  declare -A t=()
  # The configurations alternate, one repetition each round, so that a drift of the machine
  # touches all of them alike.
  for ((rep = 0; rep < REPS; rep++)); do
    for config in t1 t2 r1 r2; do
      case $config in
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
  for config in t1 t2 r1 r2; do t[$config]=$(tr ' ' '\n' <<<"${t[$config]}" | grep . | median); done
  awk -v w="$name" -v n="$nn" -v s="$steps" -v a="${t[t1]}" -v b="${t[t2]}" -v c="${t[r1]}" -v d="${t[r2]}" \
    'BEGIN {printf "| %s | %s | %s | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f |\n", w, n, s, a, b, c, d, a/b, a/d, b/d}' \
    >>"$table"
  unset t
done
cat "$table"
