#!/usr/bin/env bash
# What the order of the particle store costs: the settled bed and the after-impact state of
# bench/compare_lammps.sh, each timed in three row orders of the same particles (their input
# order, a random shuffle, and Morton order of cells of 0.15 m; none sorted during the run:
# sort_every = 0), and the shuffled one again
# with the store sorted by cell during the run ([neighbors] sort_every = SORT_EVERY), at 1 and
# 2 threads. The bed from bench/lammps/lmp_tools.py is written lattice row by lattice row, so
# its input order is already spatially coherent; a bed settled from a random packing is not.
#
# Usage: bench/store_order.sh [ELECTRODEM binary] [RUNS]
# Needs the packings compare_lammps.sh leaves in out/compare_lammps (bed_32000, impact_32000).
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${1:-build/release/apps/electrodem}
RUNS=${2:-3}
SORT_EVERY=${SORT_EVERY:-1000}
SRC=out/compare_lammps
WORK=$PWD/out/store_order
mkdir -p "$WORK"
for d in bed_32000 impact_32000; do
  [[ -f $SRC/$d/particles.csv ]] || {
    echo "store_order.sh: $SRC/$d/particles.csv is missing: run bench/compare_lammps.sh first" >&2
    exit 2
  }
done

python3 - "$SRC" "$WORK" <<'EOF'
import csv, random, sys
src, work = sys.argv[1], sys.argv[2]

def morton(ix, iy, iz):
    k = 0
    for b in range(21):
        k |= ((ix >> b) & 1) << (3 * b) | ((iy >> b) & 1) << (3 * b + 1) | ((iz >> b) & 1) << (3 * b + 2)
    return k

for name in ("bed_32000", "impact_32000"):
    rows = list(csv.reader(open(f"{src}/{name}/particles.csv")))
    head, body = rows[0], rows[1:]
    shuffled = body[:]
    random.Random(1).shuffle(shuffled)
    cell = 0.15
    key = lambda r: morton(*(int((float(r[c]) + 1000.0) / cell) for c in range(3)))
    for tag, b in (("input", body), ("shuffled", shuffled), ("morton", sorted(body, key=key))):
        with open(f"{work}/{name}_{tag}.csv", "w") as f:
            w = csv.writer(f, lineterminator="\n")
            w.writerow(head)
            w.writerows(b)
EOF

# The workloads of compare_lammps.sh: periodic y-z, skin 0.05, the bed uncharged.
timeone() { # CSV HALF STEPS THREADS SORT_EVERY EXTRA...
  local csv=$1 half=$2 steps=$3 th=$4 sort=$5
  shift 5
  local dur t
  dur=$(python3 -c "print(repr($steps * 1e-5))")
  t=$(/usr/bin/time -f "%e" env OMP_NUM_THREADS="$th" "$BIN" run bench/scenarios/lammps_deposition.toml \
    --out "$WORK/run" -q --set "particles.csv=\"$csv\"" --set scenario.duration="$dur" \
    --set scenario.output_interval="$dur" --set "domain.lo=[-3.0,-$half,-$half]" \
    --set "domain.hi=[1000.0,$half,$half]" --set 'domain.periodic=["y","z"]' \
    --set 'domain.on_exit="remove"' --set neighbors.skin=0.05 --set particles.allow_overlap=true \
    --set neighbors.sort_every="$sort" "$@" 2>&1 >/dev/null | tail -1)
  [[ $t =~ ^[0-9.]+$ ]] || { echo "store_order.sh: the run of $csv failed: $t" >&2; exit 1; }
  echo "$t"
}
median() { tr ' ' '\n' | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }

echo "| workload | threads | input order [s] | shuffled [s] | Morton [s] | shuffled, sort_every $SORT_EVERY [s] | shuffled / input | sorted / shuffled |"
echo "|---|---:|---:|---:|---:|---:|---:|---:|"
for th in 1 2; do
  for w in bed impact; do
    if [[ $w == bed ]]; then
      name=bed_32000 half=$(cat $SRC/bed_32000/half) steps=200 extra=(--set charge.qbar=0.0)
    else
      name=impact_32000 half=4.0 steps=1000 extra=(--series-every 100)
    fi
    declare -A t=()
    for tag in input shuffled morton sorted; do t[$tag]=""; done
    for ((r = 0; r < RUNS; ++r)); do # alternating, so drifts of the machine hit all four
      for tag in input shuffled morton; do
        t[$tag]+="$(timeone "$WORK/${name}_$tag.csv" "$half" $steps $th 0 "${extra[@]}") "
      done
      t[sorted]+="$(timeone "$WORK/${name}_shuffled.csv" "$half" $steps $th "$SORT_EVERY" \
        "${extra[@]}") "
    done
    mi=$(echo ${t[input]} | median) ms=$(echo ${t[shuffled]} | median)
    mm=$(echo ${t[morton]} | median) mo=$(echo ${t[sorted]} | median)
    echo "| $w $steps steps | $th | $mi | $ms | $mm | $mo | $(python3 -c "print(f'{$ms/$mi:.2f}')") | $(python3 -c "print(f'{$mo/$ms:.2f}')") |"
  done
done
