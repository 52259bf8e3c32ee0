#!/usr/bin/env bash
# ctest driver (label docs): scripts/check_function_size.sh fails on a long function and names
# it. A 160-line function beside a short one: exit 1 naming the long one only; the short
# function alone passes.
# Usage: function_size_fails.sh REPOSITORY_ROOT BUILD_DIR OUT_DIR
set -euo pipefail
root="$1" build="$2" out="$3"
rm -rf "$out" && mkdir -p "$out"
{
  echo 'int longOne(int x) {'
  for i in $(seq 1 160); do echo "  x += $i;"; done
  echo '  return x;'
  echo '}'
} >"$out/long.cpp"
echo 'int shortOne(int x) { return x + 1; }' >"$out/short.cpp"
"$root/scripts/check_function_size.sh" "$build" "$out/short.cpp" >/dev/null ||
  { echo "FAIL: a one-line function is refused"; exit 1; }
set +e
msg=$("$root/scripts/check_function_size.sh" "$build" "$out/long.cpp" "$out/short.cpp" 2>&1)
rc=$?
set -e
[ "$rc" -eq 1 ] || { echo "FAIL: exit $rc on a 162-line function, expected 1: $msg"; exit 1; }
grep -q "long.cpp:1:5: longOne, 162 lines" <<<"$msg" || { echo "FAIL: not named: $msg"; exit 1; }
if grep -q shortOne <<<"$msg"; then echo "FAIL: the short function is named: $msg"; exit 1; fi
echo ok
