#!/usr/bin/env bash
# ctest driver (label docs): scripts/check_layers.py fails on a forbidden include and names it.
# A copy of the repository's include folder gets one include that breaks a rule (an
# integrator reaching the run loop of sim/); the check must exit 1 naming the file, the line
# and the include, and must pass on the untouched copy.
# Usage: forbidden_include.sh PYTHON REPOSITORY_ROOT OUT_DIR
set -euo pipefail
py="$1" root="$2" out="$3"
rm -rf "$out" && mkdir -p "$out"
cp -r "$root/include" "$out/include"
"$py" "$root/scripts/check_layers.py" "$out" || { echo "FAIL: the untouched copy breaks a rule"; exit 1; }
target="$out/include/electrodem/integrate/velocity_verlet.hpp"
printf '#include "electrodem/sim/run.hpp"\n' >>"$target"
line=$(wc -l <"$target")
set +e
msg=$("$py" "$root/scripts/check_layers.py" "$out" 2>&1)
rc=$?
set -e
[ "$rc" -eq 1 ] || { echo "FAIL: exit $rc on a forbidden include, expected 1"; exit 1; }
grep -q "include/electrodem/integrate/velocity_verlet.hpp:$line: #include \"electrodem/sim/run.hpp\"" <<<"$msg" ||
  { echo "FAIL: the message does not name the file, line and include: $msg"; exit 1; }
grep -q "integrate may not reach the higher layer sim" <<<"$msg" || { echo "FAIL: no rule in: $msg"; exit 1; }
echo ok
