#!/usr/bin/env bash
# ctest driver (label cli): [domain] on_exit and periodic. A particle shot out of the
# box fails the run with "error" (exit 3, as before) and, with "remove", is removed, counted in
# timeseries.csv's lost column and run.json, and missing from final.csv, whose ids stay those
# of the particles; a run resumed from a checkpoint taken after the removal ends in the same
# files, bit for bit. A periodic axis is exempt from the box and adds the image columns.
# Usage: on_exit.sh ELECTRODEM_BINARY OUT_DIR
set -euo pipefail
bin="$1" out="$2"
rm -rf "$out" && mkdir -p "$out"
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

# Three particles, no gravity: 1 at z = 0.5 moving at +10 m/s leaves the box z <= 1 between
# t = 0.05 s and one step later; 0 and 2 approach along x and collide off-centre from
# t = 0.167 s on (contacts, friction and spin after the removal and the checkpoints).
cp "$(dirname "$0")/fixtures/shot.toml" "$out/shot.toml"

# "error", the default: today's numerical failure.
runs "$out/error" "$out/shot.toml"
[ "$rc" -eq 3 ] || fail "on_exit error: exit $rc, expected 3: $msg"
grep -qF "particle 1 left the domain" <<<"$msg" || fail "on_exit error: message: $msg"
! grep -q 'lost' "$out/error/run.json" || fail "on_exit error: run.json has a lost count"
head -1 "$out/error/timeseries.csv" | grep -q 'clusters_ge20$' || fail "on_exit error: timeseries header changed"

# "remove": the run succeeds with the particle counted as lost.
check_removed() { # check_removed DIR WHAT
  local dir="$1" what="$2"
  head -1 "$dir/timeseries.csv" | grep -q ',clusters_ge20,lost$' ||
    fail "$what: timeseries header: $(head -1 "$dir/timeseries.csv")"
  [ "$(sed -n 2p "$dir/timeseries.csv" | awk -F, '{ print $NF }')" = 0 ] || fail "$what: first row's lost is not 0"
  [ "$(tail -1 "$dir/timeseries.csv" | awk -F, '{ print $NF }')" = 1 ] || fail "$what: last row's lost is not 1"
  # lost never decreases and steps from 0 to 1 once, at t in [0.05, 0.05 + dt_max].
  awk -F, 'NR > 1 { if ($NF < last) bad = 1; if ($NF == 1 && last == 0 && !($2 >= 0.05 && $2 <= 0.05 + 2.5e-4)) bad = 1; last = $NF }
           END { exit bad }' "$dir/timeseries.csv" || fail "$what: the lost column is not a single step at t ~ 0.05 s"
  grep -q '"lost": 1,' "$dir/run.json" || fail "$what: run.json lost: $(cat "$dir/run.json")"
  grep -q '"lost_ids": \[1\],' "$dir/run.json" || fail "$what: run.json lost_ids: $(cat "$dir/run.json")"
  grep -q '"exit_code": 0' "$dir/run.json" || fail "$what: run.json exit code"
  [ "$(cut -d, -f1 "$dir/final.csv" | tr '\n' ' ')" = "id 0 2 " ] ||
    fail "$what: final.csv ids: $(cut -d, -f1 "$dir/final.csv" | tr '\n' ' ')"
  # Frames carry the ids: 0 1 2 before the loss, 0 2 after.
  grep -A1 'Name="id"' "$dir/frames/frame_0000.vtp" | grep -qx '0 1 2' || fail "$what: frame 0 ids"
  grep -A1 'Name="id"' "$dir/frames/frame_0004.vtp" | grep -qx '0 2' || fail "$what: frame 4 ids"
}
runs "$out/remove" "$out/shot.toml" --set 'domain.on_exit="remove"' --checkpoint-every 0.03
[ "$rc" -eq 0 ] || fail "on_exit remove: exit $rc, expected 0: $msg"
check_removed "$out/remove" "on_exit remove"
grep -q '^on_exit = "remove"$' "$out/remove/scenario.resolved.toml" || fail "on_exit remove: not in the resolved scenario"

# A resume from the older kept checkpoint (after the removal: t >= 0.15 s) gives the same files.
same() { # same REF DIR WHAT
  local f
  for f in final.csv timeseries.csv frames.pvd $(cd "$1" && ls frames/*.vtp); do
    cmp -s "$1/$f" "$2/$f" || fail "$3: $f differs from the uninterrupted run"
  done
  for key in steps restarts simulated_time_s lost lost_ids; do
    [ "$(grep "\"$key\"" "$1/run.json")" = "$(grep "\"$key\"" "$2/run.json")" ] ||
      fail "$3: run.json $key differs"
  done
}
for scheme in implicit verlet; do
  extra=()
  [ "$scheme" = verlet ] && extra=(--set 'integrator.scheme="verlet"' --set integrator.dt=1e-4)
  ref="$out/ref_$scheme" res="$out/res_$scheme"
  runs "$ref" "$out/shot.toml" --set 'domain.on_exit="remove"' "${extra[@]}" --checkpoint-every 0.03
  [ "$rc" -eq 0 ] || fail "$scheme: exit $rc: $msg"
  check_removed "$ref" "$scheme"
  cp -r "$ref" "$res"
  newest=$(ls "$res/checkpoints"/*.edc | sort | tail -1)
  rm "$newest"
  [ "$(ls "$res/checkpoints"/*.edc | wc -l)" -eq 1 ] || fail "$scheme: expected two kept checkpoints"
  set +e
  again=$("$bin" run --resume "$res" -q 2>&1 >/dev/null)
  rc=$?
  set -e
  [ "$rc" -eq 0 ] || fail "$scheme: --resume after the removal: exit $rc: $again"
  same "$ref" "$res" "$scheme --resume after the removal"
done

# A periodic z: particle 1 crosses z = 1 without a failure (the core's wrapping is not this
# test's), and final.csv and the frames carry the image counts.
runs "$out/periodic" "$out/shot.toml" --set 'domain.periodic=["z"]'
[ "$rc" -eq 0 ] || fail "periodic z: exit $rc, expected 0: $msg"
head -1 "$out/periodic/final.csv" | grep -qx 'id,species,radius,x,y,z,vx,vy,vz,wx,wy,wz,ix,iy,iz' ||
  fail "periodic z: final.csv header: $(head -1 "$out/periodic/final.csv")"
[ "$(wc -l <"$out/periodic/final.csv")" -eq 4 ] || fail "periodic z: final.csv rows"
grep -q 'Name="image" NumberOfComponents="3"' "$out/periodic/frames/frame_0000.vtp" || fail "periodic z: frame lacks image"
grep -q '^periodic = \["z"\]$' "$out/periodic/scenario.resolved.toml" || fail "periodic z: not in the resolved scenario"
# x is not periodic: a particle shot along x still fails the run.
runs "$out/periodic_x" "$out/shot.toml" --set 'domain.periodic=["z"]' --set 'particles.inline.1.velocity=[10.0, 0.0, 0.0]'
[ "$rc" -eq 3 ] || fail "periodic z, shot along x: exit $rc, expected 3: $msg"

# Bad input: exit 2 naming the key.
runs "$out/bad" "$out/shot.toml" --set 'domain.on_exit="wrap"'
[ "$rc" -eq 2 ] && grep -qF "domain.on_exit: unknown value" <<<"$msg" || fail "on_exit wrap: exit $rc: $msg"
runs "$out/bad" "$out/shot.toml" --set 'domain.periodic=["x", "x"]'
[ "$rc" -eq 2 ] && grep -qF "domain.periodic[1]: axis given twice" <<<"$msg" || fail "periodic x x: exit $rc: $msg"
echo "on_exit: all checks passed"
