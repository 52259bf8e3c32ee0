#!/usr/bin/env bash
# The Ewald slab sum of [coulomb] sum = "ewald_slab" against LAMMPS (pair_style coul/long,
# kspace_style pppm or ewald, kspace_modify slab 3.0) on the same random slab of charges and
# their images over a grounded plane (BENCHMARKS.md): the RMS relative force error of each
# against electrodem's sum at accuracy 1e-10, and the time of one force evaluation, one thread
# (LAMMPS: its loop time over 5 steps without motion, no list rebuilt).
#   bench/ewald_lammps.sh [BUILD_DIR] [N ...]     (default: build/release, 2000 8000 32000)
set -euo pipefail
build="${1:-build/release}"
shift || true
sizes=("${@:-2000 8000 32000}")
read -r -a sizes <<<"${sizes[*]}"
tool="$build/bench/electrodem_ewald_slab"
[ -x "$tool" ] || { echo "no $tool: build the benchmarks first" >&2; exit 2; }
command -v lmp >/dev/null || { echo "no lmp (Debian: apt-get install lammps)" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export OMP_NUM_THREADS=1
printf "| N | electrodem 1e-5 [s] | RMS error | LAMMPS pppm [s] | RMS error | LAMMPS ewald [s] | RMS error |\n"
printf "|---|---|---|---|---|---|---|\n"
for n in "${sizes[@]}"; do
  mkdir -p "$work/ref$n" "$work/e$n"
  ref=$("$tool" "$n" 1e-10 "$work/ref$n")
  fast=$("$tool" "$n" 1e-5 "$work/e$n")
  # LAMMPS with its own real-space cut-off (electrodem's is half the period: O(N^2) pairs, a
  # neighbour list LAMMPS cannot hold at N = 32000); the accuracy decides the rest.
  rc=0.125
  # LAMMPS' accuracy is relative to two unit charges 1 Angstrom apart (2.307e-8 N in units si):
  # ask for 1e-5 of this slab's RMS force.
  acc=$(python3 - "$work/ref$n/electrodem_forces.txt" <<'PY'
import math, sys
f = [list(map(float, l.split()[1:])) for l in open(sys.argv[1])]
rms = math.sqrt(sum(x * x + y * y + z * z for x, y, z in f) / len(f))
print("%.3e" % (1e-5 * rms / (8.9875517923e9 * 1.602176634e-19 ** 2 / 1e-20)))
PY
)
  for style in pppm ewald; do
    cat >"$work/in.$style" <<LMP
units si
atom_style charge
boundary p p f
read_data $work/ref$n/slab.data
pair_style coul/long $rc
pair_coeff * *
pair_modify table 0
kspace_style $style $acc
kspace_modify slab 3.0
neigh_modify delay 0 every 1 check yes one 20000 page 400000
thermo_style custom step pe
run 0
write_dump all custom $work/$style$n.txt id fx fy fz modify sort id
run 5
LMP
    lmp -in "$work/in.$style" -log "$work/log.$style$n" -screen none
  done
  python3 - "$work" "$n" "$fast" <<'PY'
import math, re, sys
work, n, fast = sys.argv[1], int(sys.argv[2]), sys.argv[3]
def forces(path, skip=0):
    rows = [l.split() for l in open(path).read().splitlines()[skip:]]
    return {int(r[0]): tuple(map(float, r[1:4])) for r in rows if len(r) == 4}
ref = forces(f"{work}/ref{n}/electrodem_forces.txt")
def rms(other):
    num = sum(sum((a - b) ** 2 for a, b in zip(other[i], ref[i])) for i in ref)
    den = sum(sum(a * a for a in ref[i]) for i in ref)
    return math.sqrt(num / den)
def lmp_time(style):
    log = open(f"{work}/log.{style}{n}").read()
    loops = re.findall(r"Loop time of ([0-9.e+-]+) on \d+ procs for (\d+) steps", log)
    t, steps = loops[-1]
    return float(t) / int(steps)
mine = forces(f"{work}/e{n}/electrodem_forces.txt")
cells = [f"{float(fast.split()[7]):.3g}", f"{rms(mine):.2e}"]
for style in ("pppm", "ewald"):
    cells += [f"{lmp_time(style):.3g}", f"{rms(forces(f'{work}/{style}{n}.txt', 9)):.2e}"]
print(f"| {n} | " + " | ".join(cells) + " |")
PY
done
