#!/usr/bin/env bash
# The README's main job: installs the dependencies, builds electrodem_example4 in Release,
# runs the paper's Example 4 (MODEL.md §10) and renders its pictures with gnuplot.
# Writes to out/example4 (override with --out DIR or OUT_DIR): frame_NNN.csv and .png at
# t = 0, 1/7, ..., 1 s, frames.csv, steps.csv (every accepted step), dt.png (like the paper's
# Fig. 13), summary.txt.
# Extra arguments go to the program, e.g. scripts/run.sh --example 3 --nearfield-cutoff 1.0
# (see scripts/run.sh --help).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
cmake --preset release
cmake --build --preset release --target electrodem_example4
out="${OUT_DIR:-out/example4}"
# The program takes the last --out it is given; render the same folder.
prev=""
for a in "$@"; do
  case "$a" in --out=*) out="${a#--out=}" ;; esac
  if [ "$prev" = "--out" ]; then out="$a"; fi
  prev="$a"
done
status=0
build/release/apps/electrodem_example4 --out "$out" "$@" || status=$?
# 0: done; 1: the run failed but kept the frames written so far (render those too);
# 2: bad command line (nothing was run). --help prints and writes nothing.
case " $* " in *" --help "*) exit "$status" ;; esac
if [ "$status" -ne 2 ] && [ -f "$out/frames.csv" ]; then scripts/render_frames.sh "$out"; fi
exit "$status"
