#!/usr/bin/env bash
# ctest driver (label cli): resource limits and allocation failure (docs/failures.md "Memory
# and packing work", "Pictures"). A run that cannot fit or finish is refused before anything is
# allocated (exit 2, the estimate, the limit and the key); a small `ulimit -v` or `ulimit -n`
# ends a run with a documented code, never a crash; a picture that cannot be drawn is an
# output error (exit 4) with the other outputs kept; TMPDIR plays no part. Every case failed
# before: bad_alloc after half a minute (exit 3), abort (134), segfault in pango (139), GLib's
# abort (133), libgomp's exit 1, PLplot ending the process with exit 0 and no run.json, exit 4
# "temp_directory_path", a huge count_rate exiting 0 having fed nothing.
# Usage: resources.sh ELECTRODEM_BINARY SCENARIOS_DIR OUT_DIR
set -uo pipefail
bin="$1" scenarios="$2" out="$3"
# shellcheck source=lib.sh
source "$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/lib.sh" # fail, ok, expect, private_fontconfig
rm -rf "$out" && mkdir -p "$out"
cd "$out" || exit 1
exec </dev/null # PLplot asked on stdin when it found no device
export OMP_NUM_THREADS=2
private_fontconfig "$PWD" # the runs under limits write no system font cache
quick="$scenarios/quickstart.toml"
short=(--set scenario.duration=0.01)
now_ms() { date +%s%3N; }
# A box of equal spheres: box.toml NAME COUNT RADIUS SIDE [EXTRA]
box() {
  cat >"$1.toml" <<EOF
[scenario]
name = "$1"
duration = 0.0005
output_interval = 0.0005
[[species]]
name = "a"
[[particles.rsa]]
region = "box"
lo = [0.0, 0.0, 0.0]
hi = [$4, $4, $4]
members = [ { species = "a", count = $2, radius = $3 } ]
${5:-}
EOF
}

# 1. 1e8 particles under a 4 GB limit: refused at check and at run start, well under a second,
#    with the estimate, the limit and the key (was: bad_alloc, exit 3, after 31.9 s).
box huge 100000000 0.05 1000.0
for cmd in check run; do
  t0=$(now_ms)
  args=(huge.toml)
  [ "$cmd" = run ] && args+=(--out huge_out)
  msg=$( (ulimit -v 4000000 && timeout 20 "$bin" "$cmd" "${args[@]}") 2>&1)
  rc=$?
  ms=$(($(now_ms) - t0))
  expect "1e8 particles, $cmd under ulimit -v 4 GB" "$rc" 2 "$msg" "the run needs about 130 GB" \
    "the address-space limit (ulimit -v)" "particles.rsa[0].members[0].count" "docs/failures.md"
  [ "$ms" -lt 1000 ] || fail "1e8 particles, $cmd: refused after $ms ms, expected under 1 s"
done
[ ! -e huge_out ] || fail "1e8 particles: the refused run wrote its folder"

# 2. The near-field list of 20000 particles with a cut-off spanning the box: 4e8 entries,
#    refused naming the cut-off (was: an uncaught bad_alloc in a parallel region, abort).
box nearall 20000 0.05 10.0 $'[near_field]\nenabled = true\ncutoff = 100.0'
msg=$( (ulimit -v 4000000 && timeout 20 "$bin" check nearall.toml) 2>&1)
expect "near field over 20000 particles under ulimit -v 4 GB" $? 2 "$msg" \
  "the run needs about 9.6" "near_field.cutoff"

# 3. Equal spheres beyond RSA's jamming fraction: refused at once (was: packing for seconds to
#    minutes, then "no free position").
box jam 50000 0.04 3.0
t0=$(now_ms)
msg=$(timeout 20 "$bin" check jam.toml 2>&1)
rc=$?
ms=$(($(now_ms) - t0))
expect "RSA beyond jamming" "$rc" 2 "$msg" "particles.rsa[0]" "jams at 0.3841" "count"
[ "$ms" -lt 1000 ] || fail "RSA beyond jamming: refused after $ms ms, expected under 1 s"

# 4. A feed's count_rate beyond what the run can hold: refused at check naming the key (was:
#    1e12 never finished its first steps; 1e25 and 1e300 wrapped to 0 and the run exited 0
#    having fed nothing).
for rate in 1e12 1e18 1e25 1e300; do
  msg=$(timeout 20 "$bin" check "$scenarios/print_line.toml" --set "feed.0.members.0.count_rate=$rate" 2>&1)
  expect "feed count_rate = $rate" $? 2 "$msg" "feed[0].members[0].count_rate" \
    "requests over the run"
done

# 5. Small address-space limits: a documented code, never a crash (was: libgomp's exit 1,
#    GLib's abort 133, a segfault in pango 139). An output error keeps run.json and final.csv.
#    Below about 31 MB the dynamic loader cannot map the libraries the program links (MPI's
#    among them) and nothing of electrodem runs: exit 127 with the loader's message is that,
#    not a crash; 32 MB is the smallest limit the program starts under.
for kb in 25000 32000 40000 60000; do
  msg=$( (ulimit -v "$kb" && timeout 60 "$bin" run -q "$quick" --out "lim$kb" "${short[@]}") 2>&1)
  rc=$?
  if [ "$kb" -lt 32000 ] && [ "$rc" -eq 127 ] && grep -q "error while loading shared libraries" <<<"$msg"; then
    ok "quickstart under ulimit -v $kb: the loader cannot map the libraries (exit 127)"
    continue
  fi
  case $rc in
  0 | 2 | 4 | 6) ok "quickstart under ulimit -v $kb: exit $rc" ;;
  *) fail "quickstart under ulimit -v $kb: exit $rc: $msg" ;;
  esac
  if [ "$rc" -eq 4 ] || [ "$rc" -eq 6 ]; then
    grep -q "\"exit_code\": $rc" "lim$kb/run.json" 2>/dev/null ||
      fail "quickstart under ulimit -v $kb: run.json lacks exit_code $rc"
    grep -qF "lim$kb/" <<<"$msg" || fail "quickstart under ulimit -v $kb: no file named: $msg"
  fi
done
# 60 MB is enough for quickstart and all its pictures (pango's threads get small stacks).
[ -s lim60000/deposit.png ] || fail "quickstart under ulimit -v 60000: no deposit.png"

# 6. No file descriptor for the drawing: every picture is an output error naming it, exit 4,
#    the other outputs kept (was: PLplot's "IMMEDIATE EXIT", exit 0, no run.json or montage).
msg=$( (
  for fd in $(seq 3 30); do eval "exec $fd>&-"; done
  ulimit -n 6 && timeout 60 "$bin" run -q "$quick" --out nofd "${short[@]}"
) 2>&1)
expect "quickstart under ulimit -n 6" $? 4 "$msg" "output error: cannot draw 'nofd/deposit.png'" \
  "Too many open files"
for f in run.json final.csv montage.png timeseries.csv; do
  [ -s "nofd/$f" ] || fail "quickstart under ulimit -n 6: $f missing"
done
grep -q '"exit_code": 4' nofd/run.json 2>/dev/null || fail "ulimit -n 6: run.json lacks exit_code 4"

# 7. TMPDIR missing or unwritable: the pictures do not use it (was: exit 4
#    "temp_directory_path" naming no picture; exit 0 without run.json).
for dir in "$out/no/such/folder" /proc; do
  msg=$(TMPDIR="$dir" timeout 60 "$bin" run -q "$quick" --out "tmp$(basename "$dir")" "${short[@]}" 2>&1)
  expect "TMPDIR=$dir" $? 0 "$msg"
  for f in run.json deposit.png timestep.png energy.png montage.png; do
    [ -s "tmp$(basename "$dir")/$f" ] || fail "TMPDIR=$dir: $f missing"
  done
done

# 8. TMPDIR on a full file system (a 64 kB tmpfs, where one can be mounted: as root, or in a
#    user namespace): the same (was: PLplot found no driver and ended the run with exit 0).
full="$out/fulltmp"
mkdir -p "$full"
mounted=$(
  unshare -rm --propagation private sh -c '
    mount -t tmpfs -o size=64k tmpfs "$1" 2>/dev/null || exit 99
    dd if=/dev/zero of="$1/fill" bs=4k 2>/dev/null
    TMPDIR="$1" timeout 60 "$2" run -q "$3" --out "$4" --set scenario.duration=0.01 >/dev/null 2>&1
    echo "rc=$?"' sh "$full" "$bin" "$quick" "$out/tmpfull" 2>/dev/null
)
case $mounted in
rc=0)
  ok "TMPDIR on a full tmpfs: exit 0"
  for f in run.json deposit.png energy.png montage.png; do
    [ -s "tmpfull/$f" ] || fail "TMPDIR on a full tmpfs: $f missing"
  done
  ;;
rc=*) fail "TMPDIR on a full tmpfs: $mounted" ;;
*) echo "skipped: TMPDIR on a full tmpfs (no tmpfs can be mounted here)" ;;
esac

if [ "$failures" -gt 0 ]; then
  echo "$failures failure(s)"
  exit 1
fi
echo "all resource checks passed"
