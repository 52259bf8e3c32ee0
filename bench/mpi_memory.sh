#!/usr/bin/env bash
# The peak memory of every process of `electrodem run` on one process and under mpirun
# (BENCHMARKS.md "a disjoint start"): a lattice bed of N particles (a CSV read by the
# scenario, touching their neighbours at 0.5 % overlap, on a wall) run for 7 implicit steps
# with 3 frames, on 1 process and on 2 and 4 ranks of one thread. Prints each process's peak
# resident memory (/usr/bin/time %M) and checks every final.csv against one process's.
# Usage: bench/mpi_memory.sh [BUILD_DIR]   Environment: SIDE=100 (N = SIDE^2 x SIDE/2), RANKS="2 4"
set -euo pipefail
cd "$(dirname "$0")/.."
bin="$(pwd)/${1:-build/release}/apps/electrodem"
[ -x "$bin" ] || { echo "no $bin: build the release preset first"; exit 2; }
SIDE=${SIDE:-100}
RANKS=${RANKS:-"2 4"}
# shellcheck source=bench/common.sh
source bench/common.sh
python3 - "$SIDE" >"$work/bed.csv" <<'PY'
import sys
n = int(sys.argv[1]); r = 0.05; a = 0.0995  # spacing: 0.5 % overlap
print("x,y,z,radius,species")
for k in range(n // 2):
    for j in range(n):
        for i in range(n):
            print(f"{-2 + r + k * a:.6f},{j * a:.6f},{i * a:.6f},{r},binder")
PY
cat >"$work/bed.toml" <<'TOML'
[scenario]
name = "lattice_bed"
duration = 2e-4
output_interval = 1e-4
[[species]]
name = "binder"
density = 2000.0
[[species]]
name = "substrate"
[particles]
csv = "bed.csv"
allow_overlap = true
[[walls]]
point = [-2.0, 0.0, 0.0]
normal = [1.0, 0.0, 0.0]
species = "substrate"
TOML
n=$(($(wc -l <"$work/bed.csv") - 1))
echo "| processes | N | peak resident per process [MiB] | sum [MiB] | sum / one process |"
echo "|---:|---:|---|---:|---:|"
one=0
for p in 1 $RANKS; do
  out=$work/out$p
  OMP_NUM_THREADS=1 mpiexec --allow-run-as-root --oversubscribe -x OMP_NUM_THREADS -n "$p" \
    bash -c '/usr/bin/time -f %M -o "$0.$OMPI_COMM_WORLD_RANK" "$1" run -q "$2" \
      --set neighbors.sort_every=0 --out "$3"' "$work/mem$p" "$bin" "$work/bed.toml" "$out" >/dev/null
  [ "$p" -eq 1 ] || cmp -s "$work/out1/final.csv" "$out/final.csv" ||
    { echo "final.csv on $p ranks differs from one process's"; exit 1; }
  per=$(cat "$work"/mem"$p".* | awk '{printf "%s%.0f", (NR > 1 ? ", " : ""), $1 / 1024}')
  sum=$(cat "$work"/mem"$p".* | awk '{s += $1} END {printf "%.0f", s / 1024}')
  [ "$p" -eq 1 ] && one=$sum
  echo "| $p | $n | $per | $sum | $(awk -v s="$sum" -v o="$one" 'BEGIN {printf "%.2fx", s / o}') |"
done
