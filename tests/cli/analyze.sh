#!/usr/bin/env bash
# ctest driver (label cli): `electrodem analyze` (issue 14, deliverable 5). A run with
# [analysis] conductivity = true has run.json's "conductivity"; analyze on its final.csv gives
# analysis.json with "frame", "deposit" and "conductivity", the deposit and conductivity the
# same numbers as run.json's (the same state; no bonds, which saved frames do not hold); a
# frame index reads frames/frame_N.vtp; a box given with --set is used; an unconverged solve
# is reported in the object; a bad folder, a missing frame and a bad --set are input errors
# (exit 2) naming what is wrong.
# Usage: analyze.sh ELECTRODEM_BINARY OUT_DIR
set -euo pipefail
bin="$1" out="$2"
rm -rf "$out" && mkdir -p "$out"
export OMP_NUM_THREADS=1
fail() { echo "FAIL: $*"; exit 1; }
py=python3
cp "$(dirname "$0")/fixtures/column.toml" "$out/column.toml"

"$bin" run "$out/column.toml" --out "$out/run" -q >/dev/null || fail "run: exit $?"
"$bin" analyze "$out/run" >"$out/summary.txt" || fail "analyze: exit $?"
grep -qF "analysis.json" "$out/summary.txt" || fail "summary: $(cat "$out/summary.txt")"
grep -qF "sigma* = " "$out/summary.txt" || fail "summary: $(cat "$out/summary.txt")"

$py - "$out/run" <<'PY' || fail "analysis.json against run.json"
import json, sys
d = sys.argv[1]
run = json.load(open(d + "/run.json"))
an = json.load(open(d + "/analysis.json"))
assert set(an) == {"frame", "deposit", "conductivity"}, sorted(an)
assert an["frame"]["file"] == "final.csv", an["frame"]
assert an["frame"]["time_s"] == run["simulated_time_s"], an["frame"]
assert an["frame"]["particles"] == 4
for k, v in run["deposit"].items():
    if k != "bonded_fraction":
        assert an["deposit"][k] == v, (k, an["deposit"][k], v)
c, rc = an["conductivity"], run["conductivity"]
for k in ("electrodes", "axis", "connected", "converged", "sigma_star_S_per_m", "conductance_S",
          "current_A", "current_imbalance", "particles", "percolating", "percolating_fraction",
          "contacts", "touching_lo", "touching_hi", "unknowns", "cg_iterations", "cg_residual",
          "cross_section_m2", "gap_m", "message"):
    assert c[k] == rc[k], (k, c[k], rc[k])
assert c["connected"] and c["converged"], c
assert c["particles"] == 3 and c["percolating"] == 3, c  # the one in flight is not deposit
assert c["percolating_fraction"] == 1.0
assert c["sigma_star_S_per_m"] > 0 and c["cg_residual"] <= c["cg_tolerance"], c
assert abs(c["current_lo_A"] - c["current_hi_A"]) <= 1e-8 * c["current_A"], c
PY

# A frame by index, and a box across the column's lower two spheres given with --set.
"$bin" analyze "$out/run" --frame 1 --set analysis.electrodes=box \
  --set 'analysis.box_lo=[-0.1,-0.1,0.049]' --set 'analysis.box_hi=[0.1,0.1,0.147]' \
  >/dev/null || fail "analyze --frame 1 box: exit $?"
$py - "$out/run" <<'PY' || fail "analysis.json of frame 1 with a box"
import json, sys
an = json.load(open(sys.argv[1] + "/analysis.json"))
assert an["frame"]["file"] == "frames/frame_0001.vtp", an["frame"]
assert abs(an["frame"]["time_s"] - 0.01) < 1e-12, an["frame"]
c = an["conductivity"]
assert c["electrodes"] == "box" and c["connected"], c
assert c["touching_lo"] == 1 and c["touching_hi"] == 1 and c["percolating"] == 2, c
assert abs(c["cross_section_m2"] - 0.04) < 1e-15, c
PY

# A solve cut short is reported in the object (converged false, a message), not an error.
"$bin" analyze "$out/run" --set analysis.cg_max_iterations=1 >/dev/null ||
  fail "analyze with cg_max_iterations = 1: exit $?"
$py - "$out/run" <<'PY' || fail "analysis.json of an unconverged solve"
import json, sys
c = json.load(open(sys.argv[1] + "/analysis.json"))["conductivity"]
assert c["connected"] and not c["converged"] and c["cg_iterations"] == 1, c
assert c["cg_residual"] > c["cg_tolerance"] and "inexact" in c["message"], c
PY

# Input errors: exit 2 and the path or key named.
expect_bad() { # expect_bad WHAT NEEDLE ARGS...
  local what="$1" needle="$2"
  shift 2
  set +e
  msg=$("$bin" analyze "$@" 2>&1 >/dev/null)
  rc=$?
  set -e
  [ "$rc" -eq 2 ] || fail "$what: exit $rc, expected 2: $msg"
  grep -qF -- "$needle" <<<"$msg" || fail "$what: message does not name $needle: $msg"
}
expect_bad "no folder" "$out/none" "$out/none"
mkdir -p "$out/empty"
expect_bad "no scenario" "scenario.resolved.toml" "$out/empty"
expect_bad "no frame" "frame_0099.vtp" "$out/run" --frame 99
expect_bad "bad --set" "analysis.cg_tolerance" "$out/run" --set analysis.cg_tolerance=-1
echo "analyze: all checks passed"
