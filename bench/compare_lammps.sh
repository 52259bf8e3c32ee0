#!/usr/bin/env bash
# electrodem vs LAMMPS on the same granular workload: a charged
# deposition like the paper's Example 2 (bench/scenarios/lammps_deposition.toml and
# bench/lammps/in.deposition: Hertz E = 5e10, nu = 0.3, Tsuji damping with nominal e = 0.5,
# Mindlin friction mu = 0.4, wall at x = -2, E field for x < 2 on q = 100 C/kg m, gravity,
# velocity Verlet dt = 1e-5 s), N = 2000 and N = 32000 (cylinder radius 4 instead of 1).
#
# A second workload adds the paper's near-field law (2.15), F = m_i m_j (0.5/d - 0.01/d^2)
# attractive, at N = 2000 with centre-distance cut-offs 0.5 m and 1.0 m and over all pairs
# (LAMMPS: pair_style hybrid/overlay granular table, one table per type pair; electrodem: its
# near-field law with a sharp cut-off, and over all pairs both the direct sum and the tree,
# theta = 0.5).
#
# Every deposition and bed workload is y-z periodic in both codes: a
# 2 m x 2 m cross-section for N = 2000, 8 m x 8 m for N = 32000 (16 x the particles), x
# shrink-wrapped in LAMMPS and bounded far away in electrodem ([domain] hi x = 1000 m,
# on_exit = "remove", so nothing is lost in either code).
#
# Workloads (rows of the table):
#   free_flight   the first FREE_STEPS steps from t = 0 (mostly before any contact: it measures
#                 the free flight, not the deposition; kept for comparison with earlier
#                 timings, which measured this window only)
#   whole_run     N = 2000 from t = 0 to WHOLE_STEPS steps (100000 = 1 s: the whole deposition)
#   after_impact  N = 32000 from the state at t = T_IMPACT (the front has reached the wall;
#                 both codes start from electrodem's state there, contact history empty) for
#                 IMPACT_STEPS steps
#   bed           a settled FCC bed of N = 4 k^3 uncharged spheres on the wall under gravity,
#                 every particle in contact (bench/lammps/lmp_tools.py bed), BED_STEPS steps
#                 (BED_STEPS_BIG for N >= 256000)
#   nearfield_*   N = 2000 from t = 0 for NF_STEPS steps with the near field (2.15) on, at
#                 each cut-off of NF_CUTOFFS (not periodic; bench/lammps/pair.nearfield on
#                 the LAMMPS side)
#
# Steps: install LAMMPS if missing; build electrodem (Release); make one packing per N with
# electrodem's RSA and give it to both codes; check the physics (centre of mass before the
# first contact to 1e-6, kinetic energy at 10 times); then time both codes alternately and
# print a markdown table.
#
# Parameters (environment):
#   RUNS=3            timed runs per code and configuration
#   FREE_STEPS=2000   steps of the free_flight rows ("" or 0 skips them)
#   FREE_SIZES="2000 32000"
#   WHOLE_STEPS=100000  steps of the whole_run row (0 skips it)
#   IMPACT_STEPS=20000  steps of the after_impact row (0 skips it); T_IMPACT=0.018
#   BED_SIZES="32000 256000"  BED_STEPS=1000  BED_STEPS_BIG=200
#   CHECK_STEPS=2000  steps of the physics check (N = 2000); 0 skips the check
#   PARALLEL="1 2"    electrodem OMP_NUM_THREADS / LAMMPS MPI ranks
#   E_SKIN=0.05 L_SKIN=0.1  neighbour skins [m] (each code's fastest on the whole run)
#   NF_CUTOFFS="0.5 1.0 all"  near-field workload cut-offs ("" skips it)
#   NF_STEPS=1000     steps of each timed near-field run (N = 2000)
#   NF_CHECK_STEPS=2000  steps of the near-field physics check (cut-off 0.5 m; 0 skips it)
#   ELECTRODEM=path   use this electrodem binary instead of building build/release
#   OUT=out/compare_lammps
#   PREPARE="pack_2000 bed_32000 impact_32000"  make only these states in OUT, then stop
# Quick check: RUNS=1 WHOLE_STEPS=2000 IMPACT_STEPS=200 BED_STEPS=20 BED_STEPS_BIG=5
#   NF_CUTOFFS= bench/compare_lammps.sh. The table of BENCHMARKS.md: bench/compare_lammps.sh
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
RUNS=${RUNS:-3}
FREE_STEPS=${FREE_STEPS-2000}
FREE_SIZES=${FREE_SIZES-2000 32000}
WHOLE_STEPS=${WHOLE_STEPS:-100000}
IMPACT_STEPS=${IMPACT_STEPS:-20000}
T_IMPACT=${T_IMPACT:-0.018}
BED_SIZES=${BED_SIZES-32000 256000}
BED_STEPS=${BED_STEPS:-1000}
BED_STEPS_BIG=${BED_STEPS_BIG:-200}
CHECK_STEPS=${CHECK_STEPS:-2000}
PARALLEL=${PARALLEL:-1 2}
E_SKIN=${E_SKIN:-0.05}
L_SKIN=${L_SKIN:-0.1}
OUT=${OUT:-out/compare_lammps}
NF_CUTOFFS=${NF_CUTOFFS-0.5 1.0 all}
NF_STEPS=${NF_STEPS:-1000}
NF_CHECK_STEPS=${NF_CHECK_STEPS:-2000}
NF_ALL_RC=12.0 # LAMMPS cut-off standing for "all pairs": beyond every distance of the run
DT=1e-5
TOOLS="python3 $ROOT/bench/lammps/lmp_tools.py"
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)

# ---------------------------------------------------------------- tools
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
if ! command -v lmp >/dev/null 2>&1 || ! command -v mpirun >/dev/null 2>&1; then
  $SUDO apt-get update
  $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y lammps openmpi-bin
fi
if [ ! -x /usr/bin/time ]; then
  $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y time
fi
MPIRUN=(mpirun -np)
[ "$(id -u)" -eq 0 ] && MPIRUN=(mpirun --allow-run-as-root -np)

if [ -z "${ELECTRODEM:-}" ]; then
  cmake --preset release >/dev/null
  cmake --build build/release -j"$(nproc)" --target electrodem >&2
  ELECTRODEM=$ROOT/build/release/apps/electrodem
fi
echo "electrodem: $ELECTRODEM"
echo "LAMMPS: $(lmp -h | sed -n 's/.*Simulator - \(.*\)$/\1/p' | head -1)"

# ---------------------------------------------------------------- packings
half_of() { # N -> half width of the periodic y-z cross-section
  case $1 in 2000) echo 1.0 ;; 32000) echo 4.0 ;; *) echo "N=$1: only 2000 and 32000" >&2; exit 2 ;; esac
}
pack() { # N -> $OUT/pack_N/{particles.csv,data.lmp}
  local n=$1 d=$OUT/pack_$1
  local toml=$ROOT/bench/scenarios/lammps_deposition_pack.toml
  mkdir -p "$d"
  if [ "$n" = 32000 ]; then # 16 x the particles in 16 x the cross-section (radius 4)
    sed -e 's/^radius = 1.0$/radius = 4.0/' -e 's/count = 1900,/count = 30400,/' \
      -e 's/count = 100,/count = 1600,/' "$toml" >"$d/pack.toml"
    toml=$d/pack.toml
  elif [ "$n" != 2000 ]; then
    echo "N=$n: only 2000 and 32000 are defined" >&2
    exit 2
  fi
  if [ ! -f "$d/data.lmp" ]; then
    "$ELECTRODEM" run "$toml" --out "$d/rsa" -q >&2
    $TOOLS convert "$d/rsa/final.csv" "$d/particles.csv" "$d/data.lmp" "$(half_of "$n")"
  fi
}
bed() { # N -> $OUT/bed_N/{particles.csv,data.lmp,half}
  local d=$OUT/bed_$1
  mkdir -p "$d"
  [ -f "$d/half" ] || $TOOLS bed "$1" "$d/particles.csv" "$d/data.lmp" >"$d/half"
}
impact() { # N -> $OUT/impact_N: electrodem's state at T_IMPACT, for both codes
  local n=$1 d=$OUT/impact_$1
  mkdir -p "$d"
  if [ ! -f "$d/data.lmp" ]; then
    env OMP_NUM_THREADS=2 "$ELECTRODEM" run "$ROOT/bench/scenarios/lammps_deposition.toml" \
      --out "$d/run" -q --set "particles.csv=\"$OUT/pack_$n/particles.csv\"" \
      --set "scenario.duration=$T_IMPACT" --set "scenario.output_interval=$T_IMPACT" \
      $(periodic_sets "$(half_of "$n")") >&2
    $TOOLS convert "$d/run/final.csv" "$d/particles.csv" "$d/data.lmp" "$(half_of "$n")"
  fi
}
periodic_sets() { # HALF -> electrodem --set options of the y-z periodic box
  local h=$1
  echo "--set domain.lo=[-3.0,-$h,-$h] --set domain.hi=[1000.0,$h,$h]" \
       "--set domain.periodic=[\"y\",\"z\"] --set domain.on_exit=\"remove\""
}

# Workload settings (set by the sections below): extra --set options for electrodem, the
# pair file and variables for LAMMPS.
E_EXTRA=()
L_EXTRA=(-var pairs "$ROOT/bench/lammps/pair.granular")

electrodem_cmd() { # CSV HALF STEPS THREADS OUTDIR [output_interval] -> CMD array
  local csv=$1 half=$2 steps=$3 threads=$4 dir=$5 every=${6:-}
  local dur
  dur=$(python3 -c "print(repr($steps * $DT))")
  [ -n "$every" ] || every=$dur
  CMD=(env OMP_NUM_THREADS="$threads" "$ELECTRODEM" run "$ROOT/bench/scenarios/lammps_deposition.toml"
       --out "$dir" -q --set "particles.csv=\"$csv\""
       --set "scenario.duration=$dur" --set "scenario.output_interval=$every" "${E_EXTRA[@]}")
  if [ -n "$half" ]; then
    # shellcheck disable=SC2207
    CMD+=($(periodic_sets "$half") --set "neighbors.skin=$E_SKIN")
  fi
}

lammps_cmd() { # DATA PERIODIC(0/1) STEPS RANKS LOG [thermo] -> CMD array
  local data=$1 periodic=$2 steps=$3 ranks=$4 log=$5 thermo=${6:-$(($3 / 10))}
  CMD=(env OMP_NUM_THREADS=1 "${MPIRUN[@]}" "$ranks" --bind-to none lmp
       -in "$ROOT/bench/lammps/in.deposition" -log none -screen "$log"
       -var data "$data" -var steps "$steps" -var thermo "$thermo" "${L_EXTRA[@]}")
  [ "$periodic" = 1 ] && CMD+=(-var by p -var bz p -var skin "$L_SKIN")
  return 0
}

nearfield() { # CUTOFF [VARIANT] -> E_EXTRA and L_EXTRA for the near-field workload
  local rc=$1 variant=${2:-direct} lrc=$1
  E_EXTRA=(--set near_field.enabled=true --set near_field.taper=0.0)
  if [ "$rc" = all ]; then
    E_EXTRA+=(--set 'near_field.cutoff="all_pairs"' --set "near_field.sum=$variant")
    lrc=$NF_ALL_RC
  else
    E_EXTRA+=(--set "near_field.cutoff=$rc")
  fi
  [ -f "$OUT/nf_$lrc.table" ] || $TOOLS nftable "$OUT/nf_$lrc.table" "$lrc"
  L_EXTRA=(-var pairs "$ROOT/bench/lammps/pair.nearfield" -var nftable "$OUT/nf_$lrc.table"
           -var rc "$lrc")
}
plain() {
  E_EXTRA=()
  L_EXTRA=(-var pairs "$ROOT/bench/lammps/pair.granular")
}
bedsets() { # the bed: uncharged (no field force), resting in initial contact
  E_EXTRA=(--set charge.qbar=0.0 --set particles.allow_overlap=true)
}

# PREPARE="pack_N bed_N impact_N ...": only make these states in $OUT, then stop (what
# bench/mpi_scaling.sh's LAMMPS columns read).
if [ -n "${PREPARE:-}" ]; then
  for what in $PREPARE; do
    case $what in
      pack_*) pack "${what#pack_}" ;;
      bed_*) bed "${what#bed_}" ;;
      impact_*) pack "${what#impact_}" && impact "${what#impact_}" ;;
      *) echo "PREPARE: $what is not pack_N, bed_N or impact_N" >&2; exit 2 ;;
    esac
  done
  exit 0
fi

pack 2000
for n in $FREE_SIZES; do pack "$n"; done

# ---------------------------------------------------------------- physics check
if [ "$CHECK_STEPS" -gt 0 ]; then
  echo
  echo "## Physics check (N = 2000, y-z periodic, $CHECK_STEPS steps, 1 thread / 1 rank)"
  every=$((CHECK_STEPS / 20)) # COM samples: 20 frames / thermo lines
  electrodem_cmd "$OUT/pack_2000/particles.csv" 1.0 "$CHECK_STEPS" 1 "$OUT/check_electrodem" \
    "$(python3 -c "print(repr($every * $DT))")"
  "${CMD[@]}" >&2
  lammps_cmd "$OUT/pack_2000/data.lmp" 1 "$CHECK_STEPS" 1 "$OUT/check_lammps.log" "$every"
  "${CMD[@]}" >/dev/null
  $TOOLS check "$OUT/check_electrodem" "$OUT/check_lammps.log" "$OUT/pack_2000/particles.csv" \
    "$CHECK_STEPS" || echo "WARNING: physics check failed (timings follow anyway)"
fi

if [ -n "$NF_CUTOFFS" ] && [ "$NF_CHECK_STEPS" -gt 0 ]; then
  echo
  echo "## Physics check, near-field workload (cut-off 0.5 m, N = 2000, $NF_CHECK_STEPS steps)"
  nearfield 0.5
  every=$((NF_CHECK_STEPS / 20))
  electrodem_cmd "$OUT/pack_2000/particles.csv" "" "$NF_CHECK_STEPS" 1 "$OUT/check_nf_electrodem" \
    "$(python3 -c "print(repr($every * $DT))")"
  "${CMD[@]}" >&2
  lammps_cmd "$OUT/pack_2000/data.lmp" 0 "$NF_CHECK_STEPS" 1 "$OUT/check_nf_lammps.log" "$every"
  "${CMD[@]}" >/dev/null
  $TOOLS check "$OUT/check_nf_electrodem" "$OUT/check_nf_lammps.log" "$OUT/pack_2000/particles.csv" \
    "$NF_CHECK_STEPS" || echo "WARNING: near-field physics check failed (timings follow anyway)"
  plain
fi

# ---------------------------------------------------------------- timings
RES=$OUT/results.tsv
: >"$RES"
timed() { # CODE WORKLOAD N STEPS PAR: runs CMD under /usr/bin/time, appends a line to $RES
  local t0 t1 rss
  t0=$(date +%s.%N)
  /usr/bin/time -v -o "$OUT/time.txt" "${CMD[@]}" >/dev/null
  t1=$(date +%s.%N)
  rss=$(sed -n 's/.*Maximum resident set size (kbytes): //p' "$OUT/time.txt")
  printf '%s %s %s %s %s %s %s\n' "$1" "$2" "$3" "$4" "$5" "$(python3 -c "print($t1 - $t0)")" "$rss" >>"$RES"
}
# One periodic workload, both codes alternately: WORKLOAD N STEPS CSV DATA HALF
both() {
  local work=$1 n=$2 steps=$3 csv=$4 data=$5 half=$6
  [ "$steps" -gt 0 ] || return 0
  for par in $PARALLEL; do
    for ((r = 1; r <= RUNS; ++r)); do
      echo "timing run $r/$RUNS: $work N=$n steps=$steps threads/ranks=$par" >&2
      electrodem_cmd "$csv" "$half" "$steps" "$par" "$OUT/time_electrodem"
      CMD+=(--series-every $(((steps + 9) / 10))) # like LAMMPS' thermo output every steps/10
      timed electrodem "$work" "$n" "$steps" "$par"
      lammps_cmd "$data" 1 "$steps" "$par" "$OUT/time_lammps.log"
      timed lammps "$work" "$n" "$steps" "$par"
    done
  done
}
for n in $FREE_SIZES; do
  both free_flight "$n" "${FREE_STEPS:-0}" "$OUT/pack_$n/particles.csv" "$OUT/pack_$n/data.lmp" "$(half_of "$n")"
done
both whole_run 2000 "$WHOLE_STEPS" "$OUT/pack_2000/particles.csv" "$OUT/pack_2000/data.lmp" 1.0
if [ "$IMPACT_STEPS" -gt 0 ]; then
  pack 32000
  impact 32000
  E_EXTRA=(--set particles.allow_overlap=true) # the state holds the first contacts
  both after_impact 32000 "$IMPACT_STEPS" "$OUT/impact_32000/particles.csv" "$OUT/impact_32000/data.lmp" 4.0
  plain
fi
bedsets
for n in $BED_SIZES; do
  bed "$n"
  steps=$BED_STEPS
  [ "$n" -lt 256000 ] || steps=$BED_STEPS_BIG
  both bed "$n" "$steps" "$OUT/bed_$n/particles.csv" "$OUT/bed_$n/data.lmp" "$(cat "$OUT/bed_$n/half")"
done
plain
for rc in $NF_CUTOFFS; do
  variants=direct
  [ "$rc" = all ] && variants="direct tree"
  for par in $PARALLEL; do
    for ((r = 1; r <= RUNS; ++r)); do
      echo "timing run $r/$RUNS: near field $rc, N=2000 steps=$NF_STEPS threads/ranks=$par" >&2
      for v in $variants; do
        nearfield "$rc" "$v"
        electrodem_cmd "$OUT/pack_2000/particles.csv" "" "$NF_STEPS" "$par" "$OUT/time_electrodem"
        CMD+=(--series-every $((NF_STEPS / 10)))
        w=nearfield_$rc
        [ "$v" = tree ] && w=nearfield_$rc@tree
        timed electrodem "$w" 2000 "$NF_STEPS" "$par"
      done
      lammps_cmd "$OUT/pack_2000/data.lmp" 0 "$NF_STEPS" "$par" "$OUT/time_lammps.log"
      timed lammps "nearfield_$rc" 2000 "$NF_STEPS" "$par"
    done
  done
done
plain

echo
echo "## Timings ($(nproc) cores; wall time of the whole process: start-up, I/O and, for"
echo "electrodem, observables every steps/10 and frames at the start and the end; peak RSS of"
echo "the largest process, i.e. per rank for LAMMPS with 2 ranks)"
echo
$TOOLS table "$RES"
