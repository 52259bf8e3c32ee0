#!/usr/bin/env bash
# Renders a run's output folder with gnuplot (pngcairo): one side-view PNG per frame
# (frame_NNN.png) and dt against time (dt.png, like the paper's Fig. 13).
# Usage: scripts/render_frames.sh [DIR]   (default out/example4)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
dir="${1:-out/example4}"
command -v gnuplot >/dev/null || { echo "render_frames: gnuplot not found (scripts/install-deps.sh installs it)" >&2; exit 1; }
[ -f "$dir/frames.csv" ] || { echo "render_frames: $dir/frames.csv not found" >&2; exit 1; }

label="electrodem"
if [ -f "$dir/summary.txt" ]; then label="$(head -n 1 "$dir/summary.txt")"; fi
label="${label//\"/}"

tmp="$(mktemp "$dir/.render.XXXXXX")"
trap 'rm -f "$tmp"' EXIT
count=0
while IFS=, read -r frame t file; do
  [ "$frame" = "frame" ] && continue
  # Back to front along z: nearer particles are drawn over farther ones.
  tail -n +2 "$dir/$file" | sort -t, -k5,5g > "$tmp"
  png="$dir/${file%.csv}.png"
  gnuplot -e "infile='$tmp'; outfile='$png.tmp'; tval=$t; label=\"$label\"" "$here/plot_frame.gp"
  mv "$png.tmp" "$png"
  count=$((count + 1))
done < "$dir/frames.csv"

if [ -f "$dir/steps.csv" ] && [ "$(wc -l < "$dir/steps.csv")" -gt 1 ]; then
  # dt_max as the run reports it; else the largest accepted dt.
  dtmax="$(sed -n 's/.*reaches dt_max = \([0-9.eE+-]*\).*/\1/p' "$dir/summary.txt" 2>/dev/null | head -n 1 || true)"
  [ -n "$dtmax" ] || dtmax="$(awk -F, 'NR > 1 && $3 > m { m = $3 } END { printf "%.10g", m }' "$dir/steps.csv")"
  gnuplot -e "infile='$dir/steps.csv'; outfile='$dir/dt.png.tmp'; label=\"$label\"; dtmax=$dtmax" \
    "$here/plot_dt.gp"
  mv "$dir/dt.png.tmp" "$dir/dt.png"
fi
echo "render_frames: $count frame pictures and dt.png in $dir"
