#!/usr/bin/env bash
# Regenerates the measured part of BENCHMARKS.md (between the "generated" markers): the
# machine, build flags, micro-benchmarks at 1 and 2 threads, the tree near field against the
# direct sum, the scaling plot, and (unless LAMMPS=0) the LAMMPS comparison.
#
#   bench/run_benchmarks.sh            # everything (about 30 min on 2 cores)
#   QUICK=1 LAMMPS=0 bench/run_benchmarks.sh   # a fast smoke run (small N, 1 repetition)
#
# Environment: REPS (repetitions, default 3), QUICK=1, LAMMPS=0/1/reuse (reuse: keep the table
# of the last comparison in OUT, if there is one), plus compare_lammps.sh's.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
REPS=${REPS:-3}
QUICK=${QUICK:-0}
LAMMPS=${LAMMPS:-1}
OUT=${OUT:-out/benchmarks}
mkdir -p "$OUT"

scripts/install-deps.sh >/dev/null
cmake --preset bench >/dev/null
cmake --build --preset bench --target electrodem_bench >/dev/null
BIN=build/bench/bench/electrodem_bench

filter='.'
[ "$QUICK" = 1 ] && { REPS=1; filter='/2000(/|$)|Law'; }
for t in 1 2; do
  echo "micro-benchmarks, OMP_NUM_THREADS=$t" >&2
  OMP_NUM_THREADS=$t "$BIN" --benchmark_filter="$filter" --benchmark_repetitions="$REPS" \
    --benchmark_report_aggregates_only=true --benchmark_format=json \
    --benchmark_out="$OUT/micro_t$t.json" --benchmark_out_format=json >/dev/null
done

lammpsTable="$OUT/lammps.md"
if [ "$LAMMPS" = reuse ] && [ -s "$lammpsTable" ]; then
  echo "LAMMPS comparison: reusing $lammpsTable (LAMMPS=reuse)" >&2
elif [ "$LAMMPS" = 1 ] || [ "$LAMMPS" = reuse ]; then
  echo "LAMMPS comparison" >&2
  OUT="$OUT/compare_lammps" bench/compare_lammps.sh >"$lammpsTable"
else
  echo "(LAMMPS comparison not run: LAMMPS=0)" >"$lammpsTable"
fi

python3 bench/make_tables.py "$OUT" "$lammpsTable" >"$OUT/generated.md"
gnuplot -e "dir='$OUT'" bench/plot_benchmarks.gp
cp "$OUT/scaling.png" "$OUT/near_field_tree.png" docs/gallery/ 2>/dev/null || true

# Splice the generated part into BENCHMARKS.md, keeping the prose around it.
python3 - "$OUT/generated.md" <<'PY'
import sys, pathlib
gen = pathlib.Path(sys.argv[1]).read_text()
p = pathlib.Path("BENCHMARKS.md")
s = p.read_text()
b, e = "<!-- generated:begin -->", "<!-- generated:end -->"
if b in s and e in s:
    s = s[: s.index(b) + len(b)] + "\n" + gen + s[s.index(e):]
else:
    s += "\n" + b + "\n" + gen + e + "\n"
tmp = p.with_suffix(".md.tmp")
tmp.write_text(s)
tmp.replace(p)
PY
echo "BENCHMARKS.md updated from $OUT" >&2
