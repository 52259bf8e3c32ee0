#!/usr/bin/env bash
# ctest driver (label cli): `electrodem analyze`. A run with
# [analysis] conductivity = true has run.json's "conductivity"; analyze on its final.csv gives
# analysis.json with "frame", "deposit" and "conductivity", the deposit and conductivity the
# same numbers as run.json's (the same state; no bonds, which saved frames do not hold); a
# frame index reads frames/frame_N.vtp; a box given with --set is used; an unconverged solve
# is reported in the object; a bad folder, a missing frame and a bad --set are input errors
# (exit 2) naming what is wrong, and so is every broken input (final.csv cut or padded or
# not of the run.json's count, a frame whose NumberOfPoints disagrees with its arrays or its
# size, a bad --frame) and a folder a run (here a --resume) is writing.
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
# A frame other than the final state is analysed beside the final state's analysis.json,
# which stays as it was.
$py - "$out/run" <<'PY' || fail "analysis_frame_0001.json of frame 1 with a box"
import json, sys
an = json.load(open(sys.argv[1] + "/analysis_frame_0001.json"))
final = json.load(open(sys.argv[1] + "/analysis.json"))
assert final["frame"]["file"] == "final.csv", final["frame"]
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

quick="$(dirname "$0")/../../scenarios/quickstart.toml"
wait_for() { for _ in $(seq 1 300); do "$@" && return 0; sleep 0.1; done; return 1; }
has_checkpoint() { compgen -G "$out/long/checkpoints/checkpoint_*.edc" >/dev/null; }

# Broken inputs: every file analyze reads must be whole and agree with what it declares and
# with the run's record, or exit 2 naming the file and what is wrong; nothing is written.
broken() { # broken NAME: a copy of the run to break
  rm -rf "$out/$1" && cp -r "$out/run" "$out/$1" && rm -f "$out/$1/analysis.json"
}
untouched() { # untouched NAME WHAT: no analysis.json was written
  [ ! -e "$out/$1/analysis.json" ] || fail "$2: analysis.json written"
}
# A run of 44 particles (quickstart), interrupted: its final.csv cut inside the last number,
# or after row 22's id, was analysed as 44 and 22 particles.
"$bin" run "$quick" -q --out "$out/long" --set scenario.duration=20 --checkpoint-every 0.01s \
  >/dev/null 2>&1 &
pid=$!
wait_for has_checkpoint || fail "the quickstart run wrote no checkpoint"
kill -INT "$pid" && wait "$pid" || true
"$bin" analyze "$out/long" >/dev/null || fail "analyze of the interrupted run: exit $?"
long="$out/long/final.csv"
rm -rf "$out/cut_row" && cp -r "$out/long" "$out/cut_row" && rm "$out/cut_row/analysis.json"
head -c $(($(stat -c %s "$long") - 5)) "$long" >"$out/cut_row/final.csv"
expect_bad "final.csv cut inside its last row" "cut_row/final.csv:45: the file ends inside a row" \
  "$out/cut_row"
untouched cut_row "final.csv cut inside its last row"
rm -rf "$out/cut_id" && cp -r "$out/long" "$out/cut_id"
{ head -n 23 "$long" && printf 22; } >"$out/cut_id/final.csv"
expect_bad "final.csv cut after an id" "cut_id/final.csv:24: the file ends inside a row" "$out/cut_id"
csv="$out/run/final.csv"
broken cut_rows && head -n 3 "$csv" >"$out/cut_rows/final.csv"
expect_bad "final.csv cut after a row" "2 particle rows, but the run's record (run.json) counts 4" \
  "$out/cut_rows"
broken header_only && head -n 1 "$csv" >"$out/header_only/final.csv"
expect_bad "header-only final.csv" "header_only/final.csv: 0 particle rows" "$out/header_only"
broken twice && { cat "$csv" && tail -n 1 "$csv"; } >"$out/twice/final.csv"
expect_bad "final.csv with a row twice" "twice/final.csv:6: more particle rows than the 4" "$out/twice"
broken sparse_csv && truncate -s 200M "$out/sparse_csv/final.csv"
expect_bad "final.csv padded to 200 MB" "209715200 bytes, more than the" "$out/sparse_csv"
broken no_record && rm "$out/no_record/run.json"
expect_bad "final.csv without run.json" "no $out/no_record/run.json beside it" "$out/no_record"

frame1="frames/frame_0001.vtp"
broken points_1e12 && sed -i 's/NumberOfPoints="4"/NumberOfPoints="1e12"/' "$out/points_1e12/$frame1"
expect_bad "NumberOfPoints 1e12" 'Piece NumberOfPoints "1e12" is not a count' "$out/points_1e12" --frame 1
broken points_big && sed -i 's/"4"/"1000000000000"/g' "$out/points_big/$frame1"
expect_bad "NumberOfPoints 1000000000000" "Piece NumberOfPoints 1000000000000 needs at least" \
  "$out/points_big" --frame 1
broken points_neg && sed -i 's/NumberOfPoints="4"/NumberOfPoints="-5"/' "$out/points_neg/$frame1"
expect_bad "NumberOfPoints -5" 'Piece NumberOfPoints "-5" is not a count' "$out/points_neg" --frame 1
broken points_3 && sed -i 's/"4"/"3"/g' "$out/points_3/$frame1"
expect_bad "NumberOfPoints 3 of 4 points" 'DataArray "radius": more than 3 values' "$out/points_3" \
  --frame 1
# A sparse 200 MB frame is refused from its head, under a memory limit it would not fit in.
broken sparse_vtp && truncate -s 200M "$out/sparse_vtp/$frame1"
set +e
msg=$(ulimit -v 150000 && "$bin" analyze "$out/sparse_vtp" --frame 1 2>&1 >/dev/null)
rc=$?
set -e
[ "$rc" -eq 2 ] || fail "sparse 200 MB frame: exit $rc, expected 2: $msg"
grep -qF "frame_0001.vtp: 209715200 bytes, more than the" <<<"$msg" || fail "sparse frame: $msg"
untouched sparse_vtp "sparse 200 MB frame"
# The frame the nozzle axis is taken from is read as strictly (the default frame is final.csv).
broken sparse_first && truncate -s 200M "$out/sparse_first/frames/frame_0000.vtp"
expect_bad "sparse 200 MB frame 0" "frame_0000.vtp: 209715200 bytes" "$out/sparse_first"
broken vtp_cut && head -c 1500 "$out/run/$frame1" >"$out/vtp_cut/$frame1"
expect_bad "frame cut" "frame_0001.vtp: does not end with </VTKFile>" "$out/vtp_cut" --frame 1
broken pvd_time && sed -i 's/timestep="0.01"/timestep="0.015"/' "$out/pvd_time/frames.pvd"
expect_bad "frame time against frames.pvd" "TimeValue 0.01, but $out/pvd_time/frames.pvd lists it" \
  "$out/pvd_time" --frame 1

expect_bad "--frame beyond every integer" "not a frame of this run: $out/run/frames.pvd lists 3" \
  "$out/run" --frame 99999999999999999999999
expect_bad "--frame empty" 'analyze --frame "": empty' "$out/run" --frame ""

# analyze beside a --resume that writes the folder: analyze refuses at once (the folder's
# lock, shared, is not granted while a run holds it) and the resume goes on undisturbed.
"$bin" run --resume "$out/long" -q >/dev/null 2>"$out/resume.txt" &
pid=$!
holds_lock() { [ "$(cat "$out/long/.electrodem.lock" 2>/dev/null)" = "$pid" ]; }
wait_for holds_lock || fail "resume: never took the folder's lock"
expect_bad "analyze during a resume" \
  "analyze $out/long: the output folder is being written by an electrodem run (pid $pid)" \
  "$out/long"
kill -0 "$pid" 2>/dev/null || fail "resume: ended while analyze ran: $(cat "$out/resume.txt")"
kill -INT "$pid"
set +e
wait "$pid"
rc=$?
set -e
[ "$rc" -eq 130 ] || fail "resume beside analyze: exit $rc, expected 130: $(cat "$out/resume.txt")"
echo "analyze: all checks passed"
