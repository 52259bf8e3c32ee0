#!/usr/bin/env bash
# Every function in src/ stays under 150 lines (ARCHITECTURE.md, "Layers"): clang-tidy's
# readability-function-size, which counts a lambda's lines in its enclosing function.
# Usage: check_function_size.sh BUILD_DIR [FILE...]
#   BUILD_DIR holds compile_commands.json; FILEs default to every src/**/*.cpp of the tree the
#   script is in. Exit 0 when every function is short enough, 1 with one line per offender
#   (file:line: function, its length), 2 when clang-tidy is missing or fails to parse.
set -euo pipefail
limit=150
build="$1"
shift
root="$(cd "$(dirname "$0")/.." && pwd)"
tidy=$(command -v clang-tidy-14 || command -v clang-tidy || true)
[ -n "$tidy" ] || { echo "check_function_size: clang-tidy not found (Debian: clang-tidy-14)"; exit 2; }
[ -f "$build/compile_commands.json" ] ||
  { echo "check_function_size: $build/compile_commands.json not found (configure first)"; exit 2; }
if [ $# -eq 0 ]; then
  mapfile -t files < <(find "$root/src" -name '*.cpp' | sort)
else
  files=("$@")
fi
config="{Checks: '-*,readability-function-size', CheckOptions: [{key: readability-function-size.LineThreshold, value: $limit}]}"
report=$(mktemp)
trap 'rm -f "$report"' EXIT
# One clang-tidy per file, as many at once as there are cores.
set +e
printf '%s\0' "${files[@]}" |
  xargs -0 -n 1 -P "$(nproc)" "$tidy" -p "$build" --quiet --config="$config" >"$report" 2>&1
rc=$?
set -e
offenders=$(sed 's/\x1b\[[0-9;]*m//g' "$report" |
  awk -v root="$root/" '
    /warning: function .* exceeds recommended size/ {
      split($0, a, ": warning: "); where = a[1]; sub(root, "", where)
      match($0, /function '\''[^'\'']*'\''/); name = substr($0, RSTART + 10, RLENGTH - 11)
      next_is_note = 1; next }
    next_is_note && /note: [0-9]+ lines/ {
      match($0, /[0-9]+ lines/); print where ": " name ", " substr($0, RSTART, RLENGTH)
      next_is_note = 0 }')
if [ -n "$offenders" ]; then
  echo "functions over $limit lines (split them into named steps):"
  echo "$offenders"
  exit 1
fi
if [ "$rc" -ne 0 ]; then
  echo "check_function_size: clang-tidy failed:"
  grep -v "warnings generated" "$report" | head -40
  exit 2
fi
echo "every function in ${#files[@]} files is under $limit lines"
