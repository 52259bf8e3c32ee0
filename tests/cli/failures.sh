#!/usr/bin/env bash
# ctest driver (label cli): numerical failures and output errors. A numerical
# failure (dt below its floor, a particle leaving [domain], NaN/Inf) exits 3 with a message
# naming the time, the particles and the likely cause, and keeps the last accepted state as a
# frame, a checkpoint and final.csv. An output folder that cannot be written is bad input
# (exit 2); a file that cannot be written during the run (file size limit) exits 4 naming the
# file, with no partial or temporary file left.
# Usage: failures.sh ELECTRODEM_BINARY SCENARIOS_DIR OUT_DIR
set -euo pipefail
bin="$1" scenarios="$2" out="$3"
rm -rf "$out" && mkdir -p "$out"
# shellcheck source=lib.sh
source "$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/lib.sh" # private_fontconfig
private_fontconfig "$(cd "$out" && pwd)" # the runs under ulimit -f write no system font cache
export OMP_NUM_THREADS=1
fail() { echo "FAIL: $*"; exit 1; }

# runs DIR ARGS...: runs electrodem, leaves its exit code in $rc and stderr in $msg.
runs() {
  local dir="$1"
  shift
  set +e
  msg=$("$bin" run "$@" --out "$dir" -q 2>&1 >/dev/null)
  rc=$?
  set -e
}
has() { grep -qF -- "$2" <<<"$msg" || fail "$1: the message lacks '$2': $msg"; }

# kept DIR WHAT: the last accepted state is kept, readable and finite: the frame the message
# names (VTK, complete), a checkpoint that --resume reads (and, the scenario being the same,
# fails on again with exit 3, not 2), final.csv without NaN/Inf, run.json saying so.
kept() {
  local dir="$1" what="$2" frame ck again
  frame=$(sed -n 's/.*Kept the last [^,]*state[^,]*, t = [^:]*: frame \([^ ,]*\).*/\1/p' <<<"$msg")
  [ -n "$frame" ] || fail "$what: the message names no frame: $msg"
  [ -s "$frame" ] && grep -q '</VTKFile>' "$frame" || fail "$what: frame $frame missing or incomplete"
  grep -qF "$(basename "$frame")" "$dir/frames.pvd" || fail "$what: frames.pvd does not list $frame"
  ck=$(sed -n 's/.*checkpoint \([^ ,]*\.edc\).*/\1/p' <<<"$msg")
  [ -n "$ck" ] && [ -s "$ck" ] || fail "$what: no checkpoint named or written: $msg"
  [ "$(dirname "$ck")" = "$dir/checkpoints" ] || fail "$what: checkpoint $ck not in $dir/checkpoints"
  ! grep -qiE 'nan|inf' "$dir/final.csv" || fail "$what: final.csv holds non-finite values"
  [ "$(wc -l <"$dir/final.csv")" -gt 1 ] || fail "$what: final.csv has no rows"
  grep -q '"exit_code": 3' "$dir/run.json" || fail "$what: run.json lacks exit code 3"
  grep -q '"exit_status": "numerical failure"' "$dir/run.json" || fail "$what: run.json status"
  # The frame is the state of final.csv: the same time as the last accepted one.
  local tmsg tframe
  tmsg=$(sed -n 's/.*Kept the last [^,]*state[^,]*, t = \([^ ]*\) s.*/\1/p' <<<"$msg")
  tframe=$(sed -n 's/.*Name="TimeValue"[^>]*>\([^<]*\)<.*/\1/p' "$frame")
  awk -v a="$tmsg" -v b="$tframe" 'BEGIN { d = a - b; exit !(d * d <= 1e-12 * (a * a + 1e-30)) }' ||
    fail "$what: frame time $tframe is not the kept state's t = $tmsg"
  set +e
  again=$("$bin" run --resume "$dir" -q 2>&1 >/dev/null)
  local rc2=$?
  set -e
  [ "$rc2" -eq 3 ] || fail "$what: --resume from the kept checkpoint: exit $rc2, expected 3 (the same failure): $again"
}

# two_particles NAME DURATION OUTPUT_INTERVAL VZ: a scenario on stdout, particle 0 at rest at
# the origin, particle 1 at z = 0.5 moving at VZ along z, no gravity (more may be appended).
two_particles() {
  cat <<EOF
[scenario]
name = "$1"
duration = $2
output_interval = $3
[[species]]
name = "binder"
[[particles.inline]]
position = [0.0, 0.0, 0.0]
radius = 0.05
species = "binder"
[[particles.inline]]
position = [0.0, 0.0, 0.5]
velocity = [0.0, 0.0, $4]
radius = 0.05
species = "binder"
[gravity]
g = [0.0, 0.0, 0.0]
EOF
}

# 1. dt below its floor: contacts 1e6 times stiffer than the paper's with the floor raised to
#    dt0 = dt_max, so the first restart (at the first contact) is a failure.
floor=(--set 'species.0.kp0=1e13' --set 'species.1.kp0=1e13' --set integrator.dt0=2.5e-4
  --set integrator.dt_min=2.5e-4)
runs "$out/floor" "$scenarios/quickstart.toml" "${floor[@]}"
[ "$rc" -eq 3 ] || fail "dt floor: exit $rc, expected 3: $msg"
has "dt floor" "numerical failure: time step collapsed at t = "
has "dt floor" "below the floor dt_min = 0.00025 s"
grep -qE 'particles [0-9]+ and [0-9]+ overlap by [0-9.]+% of the smaller radius' <<<"$msg" ||
  grep -qE 'particle [0-9]+ penetrates wall' <<<"$msg" || fail "dt floor: no contact named: $msg"
has "dt floor" "Likely cause: "
has "dt floor" "the contact stiffness"
kept "$out/floor" "dt floor"

# 2. A particle leaving [domain]: particle 1 starts at z = 0.5 moving at +10 m/s, nothing acts
#    on it, the box ends at z = 1: it leaves between t = 0.05 s and one step later.
{
  two_particles escape 0.2 0.05 10.0
  printf '[domain]\nlo = [-1.0, -1.0, -1.0]\nhi = [1.0, 1.0, 1.0]\n'
} >"$out/escape.toml"
"$bin" check "$out/escape.toml" >/dev/null
runs "$out/escape" "$out/escape.toml"
[ "$rc" -eq 3 ] || fail "domain: exit $rc, expected 3: $msg"
has "domain" "particle 1 left the domain lo = (-1, -1, -1), hi = (1, 1, 1) at t = "
tleave=$(sed -n 's/.*left the domain.* at t = \([^ ]*\) s: position.*/\1/p' <<<"$msg")
zleave=$(sed -n 's/.*: position (0, 0, \([^)]*\)) m, velocity (0, 0, [^)]*) m\/s.*/\1/p' <<<"$msg")
awk -v t="$tleave" -v z="$zleave" 'BEGIN { exit !(t >= 0.05 && t <= 0.05 + 2.5e-4 && z > 1) }' ||
  fail "domain: left at t = '$tleave', z = '$zleave'; expected t in [0.05, 0.05 + dt_max], z > 1: $msg"
kept "$out/escape" "domain"
# The kept state is the last one inside: particle 1's z in final.csv is <= 1.
awk -F, '$1 == 1 && !($6 <= 1) { bad = 1 } END { exit bad }' "$out/escape/final.csv" ||
  fail "domain: final.csv is not the last state inside the box: $(cat "$out/escape/final.csv")"
# The domain reproduces through scenario.resolved.toml.
grep -q '^\[domain\]' "$out/escape/scenario.resolved.toml" || fail "domain: not in the resolved scenario"
runs "$out/escape2" "$out/escape/scenario.resolved.toml"
[ "$rc" -eq 3 ] && grep -qF "particle 1 left the domain" <<<"$msg" ||
  fail "domain: the resolved scenario does not reproduce the failure: $msg"
cmp -s "$out/escape/final.csv" "$out/escape2/final.csv" || fail "domain: resolved run differs"

# 3. NaN/Inf: a field of 1e308 N/C overflows the force. Velocity Verlet stores it and stops at
#    the non-finite state; the implicit sweeps diverge until the step floor.
runs "$out/nan" "$out/escape.toml" --set 'electric.E=[1e308, 0, 0]' --set 'integrator.scheme="verlet"' \
  --set integrator.dt=1e-4
[ "$rc" -eq 3 ] || fail "non-finite (verlet): exit $rc, expected 3: $msg"
has "non-finite" "non-finite position"
has "non-finite" "At t = 0 s particles 0 (position, velocity) and 1 (position, velocity) are not finite"
has "non-finite" "Likely cause: a force became NaN or infinite"
kept "$out/nan" "non-finite (verlet)"
runs "$out/nanimp" "$out/escape.toml" --set 'electric.E=[1e308, 0, 0]'
[ "$rc" -eq 3 ] || fail "non-finite (implicit): exit $rc, expected 3: $msg"
has "diverged" "the sweeps diverged to a non-finite state"
has "diverged" "time step collapsed at t = 0 s"
kept "$out/nanimp" "non-finite (implicit)"

# 4. An output folder that cannot be created or written: bad input before anything runs.
touch "$out/plainfile"
runs "$out/plainfile/sub" "$scenarios/quickstart.toml"
[ "$rc" -eq 2 ] || fail "--out beneath a file: exit $rc, expected 2: $msg"
has "--out beneath a file" "--out $out/plainfile/sub: cannot create the output folder: "
[ -f "$out/plainfile" ] || fail "--out beneath a file: the file was replaced"
runs "$out/plainfile" "$scenarios/quickstart.toml"
[ "$rc" -eq 2 ] || fail "--out a regular file: exit $rc, expected 2: $msg"
has "--out a regular file" "$out/plainfile: exists and is not a folder"
if [ "$(id -u)" -ne 0 ]; then # root writes anywhere: no permission test then
  mkdir -p "$out/readonly" && chmod 555 "$out/readonly"
  runs "$out/readonly" "$scenarios/quickstart.toml"
  chmod 755 "$out/readonly"
  [ "$rc" -eq 2 ] || fail "read-only --out: exit $rc, expected 2: $msg"
  has "read-only --out" "$out/readonly"
  [ -z "$(ls -A "$out/readonly")" ] || fail "read-only --out: files left: $(ls -A "$out/readonly")"
fi

# 5. A file that cannot be written during the run: RLIMIT_FSIZE (bash: KiB) makes writes past
#    it fail with EFBIG (SIGXFSZ ignored). Exit 4 naming the file, no temporary or partial
#    file left: every file there is complete.
complete() { # complete DIR WHAT
  local f
  [ -z "$(find "$1" -name '*.tmp*')" ] || fail "$2: temporary files left: $(find "$1" -name '*.tmp*')"
  for f in "$1"/frames/*.vtp; do
    [ -e "$f" ] || continue
    tail -n 1 "$f" | grep -q '</VTKFile>' || fail "$2: partial frame $f"
  done
  if [ -e "$1/timeseries.csv" ]; then
    awk -F, 'NR == 1 { n = NF; next } NF != n { bad = 1 } END { exit bad }' "$1/timeseries.csv" ||
      fail "$2: partial timeseries.csv"
    [ "$(tail -c 1 "$1/timeseries.csv" | od -An -c | tr -d ' ')" = '\n' ] || fail "$2: timeseries.csv cut off"
  fi
  if [ -e "$1/run.json" ]; then
    grep -q '"exit_code": 4' "$1/run.json" || fail "$2: run.json lacks exit code 4"
    tail -n 1 "$1/run.json" | grep -q '}' || fail "$2: partial run.json"
  fi
}
# 5a. The time series (rewritten as it grows) passes 100 KiB after about 1300 steps.
two_particles drift 2.0 0.5 1.0 >"$out/drift.toml"
set +e
msg=$(trap '' XFSZ; ulimit -f 100; "$bin" run "$out/drift.toml" --out "$out/full" -q 2>&1 >/dev/null)
rc=$?
set -e
[ "$rc" -eq 4 ] || fail "file size limit (timeseries): exit $rc, expected 4: $msg"
has "file size limit (timeseries)" "output error: cannot write '$out/full/timeseries.csv': File too large"
has "file size limit (timeseries)" "the run stopped at t = "
complete "$out/full" "file size limit (timeseries)"
[ -s "$out/full/final.csv" ] || fail "file size limit (timeseries): final.csv (small) not written"
# 5b. The first picture of the quickstart (about 160 KB) does not fit 100 KiB.
set +e
msg=$(trap '' XFSZ; ulimit -f 100; "$bin" run "$scenarios/quickstart.toml" --out "$out/fullpng" -q 2>&1 >/dev/null)
rc=$?
set -e
[ "$rc" -eq 4 ] || fail "file size limit (png): exit $rc, expected 4: $msg"
has "file size limit (png)" "output error: cannot write '$out/fullpng/frames/frame_0000.png'"
complete "$out/fullpng" "file size limit (png)"
[ ! -e "$out/fullpng/frames/frame_0000.png" ] || fail "file size limit (png): a partial PNG is left"
# 5c. impacts.csv, an output a checkpoint also needs, cannot be written at a periodic
#     checkpoint (between frames: the only frames are the first and the last): an output error
#     (exit 4) naming it, not "checkpoint not written" and a run that goes on. The file is made
#     a folder once the first checkpoint is there. The run is long (20 s of simulated time), so
#     that it cannot end before the swap on a fast machine (at 0.4 s it sometimes did, exit 0);
#     it stops at the next checkpoint after the swap, so the length costs nothing.
set +e
"$bin" run "$scenarios/quickstart.toml" --set scenario.duration=20 --set scenario.output_interval=20 \
  --checkpoint-every 0.01 --out "$out/impacts" -q 2>"$out/impacts.stderr" >/dev/null &
pid=$!
for _ in $(seq 1 600); do
  ls "$out/impacts/checkpoints/"*.edc >/dev/null 2>&1 && break
  sleep 0.05
done
until mkdir "$out/impacts/impacts.csv.swap" 2>/dev/null && touch "$out/impacts/impacts.csv.swap/x" &&
  rm -f "$out/impacts/impacts.csv" && mv -T "$out/impacts/impacts.csv.swap" "$out/impacts/impacts.csv"; do
  rm -rf "$out/impacts/impacts.csv.swap"
done
wait "$pid"
rc=$?
set -e
msg=$(cat "$out/impacts.stderr")
[ "$rc" -eq 4 ] || fail "impacts.csv at a checkpoint: exit $rc, expected 4: $msg"
has "impacts.csv at a checkpoint" "output error: cannot rename the temporary file onto '$out/impacts/impacts.csv'"
! grep -qF "checkpoint not written" <<<"$msg" || fail "impacts.csv at a checkpoint: reported as a checkpoint: $msg"
grep -q '"exit_code": 4' "$out/impacts/run.json" || fail "impacts.csv at a checkpoint: run.json lacks exit code 4"

# 6. A numerical failure in a print, whose particles come from a feed and leave at the box: the
#    last good state (with another particle count than the failed one) is kept and reported as
#    for any other run: exit 3, the report, the frame, the checkpoint, final.csv and run.json.
#    The cause is ranked at that state: the field the particles were about to enter.
print="$scenarios/print_line.toml"
runs "$out/print_region" "$print" --set scenario.duration=0.4 --set 'electric.E=[1e300,0,0]' \
  --set electric.x0=-1.4
[ "$rc" -eq 3 ] || fail "print, extreme field in a region: exit $rc, expected 3: $msg"
kept "$out/print_region" "print, extreme field in a region"
has "print, extreme field in a region" "Likely cause: at the last good state (t = "
has "print, extreme field in a region" "the electric field where it acts (|E| up to 1e+300 N/C)"
! grep -qF "output error" <<<"$msg" || fail "print, extreme field in a region: an output error: $msg"
# The first fed particle fails at once: the kept state is the print's first, with no particle.
first_particle() { # first_particle DIR WHAT
  [ "$rc" -eq 3 ] || fail "$2: exit $rc, expected 3: $msg"
  has "$2" "Kept the last saved good state (saved every 50 steps and at each frame), t = 0 s"
  ! grep -qF "output error" <<<"$msg" || fail "$2: an output error: $msg"
  ls "$1"/checkpoints/checkpoint_*.edc >/dev/null 2>&1 || fail "$2: no checkpoint"
  [ "$(wc -l <"$1/final.csv")" -eq 1 ] || fail "$2: final.csv should hold the header only"
  grep -q '"exit_code": 3' "$1/run.json" || fail "$2: run.json lacks exit code 3"
  local again rc2
  set +e
  again=$("$bin" run --resume "$1" -q 2>&1 >/dev/null)
  rc2=$?
  set -e
  [ "$rc2" -eq 3 ] || fail "$2: --resume from the kept checkpoint: exit $rc2, expected 3: $again"
}
runs "$out/print_e" "$print" --set scenario.duration=0.05 --set 'electric.E=[1e300,0,0]'
first_particle "$out/print_e" "print, E = 1e300"
runs "$out/print_q" "$print" --set scenario.duration=0.05 --set charge.qbar=1e200
first_particle "$out/print_q" "print, qbar = 1e200"
runs "$out/print_map" "$scenarios/print_field_map.toml" --set scenario.duration=0.05 \
  --set electric.E_map_scale=1e300
first_particle "$out/print_map" "print, field map scaled by 1e300"
has "print, field map scaled by 1e300" "electric.E, its map or the charges"

# 7. The likely cause is the force that drives the blow-up, not its consequence: a charge of
#    1e30 (per unit area or per particle) in the quickstart's 100 N/C drives particles to
#    1e16 m/s, where their drag balances the field.
for charge in "charge.qbar=1e30" "charge.qbar=-1e30 charge.rule=\"per_particle\""; do
  sets=()
  for kv in $charge; do sets+=(--set "$kv"); done
  runs "$out/charged" "$scenarios/quickstart.toml" "${sets[@]}"
  [ "$rc" -eq 3 ] || fail "$charge: exit $rc, expected 3: $msg"
  cause=$(sed -n 's/.*Likely cause: //p' <<<"$msg")
  grep -qF "the electric field " <<<"$cause" ||
    fail "$charge: the cause does not name the field: $cause"
  grep -qE "charge -?[0-9.]+e\+(28|30) C" <<<"$cause" || fail "$charge: the cause does not name the charge: $cause"
  ! grep -qF "gas drag" <<<"$cause" || fail "$charge: the drag is named as the cause: $cause"
  rm -rf "$out/charged"
done
echo ok
