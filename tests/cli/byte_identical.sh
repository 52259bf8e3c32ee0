#!/usr/bin/env bash
# ctest driver (label cli): the outputs of the run driver are byte-identical to those of the
# CLI before the run loop moved into the library. A few short runs cover the
# paths of the loop: frames and series rows (every step and every 3rd), contacts, periodic
# checkpoints and --resume, a numerical failure with its kept state ([domain] on_exit =
# "error", velocity Verlet), on_exit = "remove" with lost ids. Every output file's SHA-256 is
# compared with tests/cli/byte_identical.sha256; run.json without its wall_time_s, start_time
# and git_commit lines, the log and stderr without wall times. Checkpoints hold wall times:
# instead, a run resumed from one must end in the same files as the uninterrupted run.
#
# The digests were taken with the CLI of commit deaf35f (before the run driver moved into the library). A change
# that alters outputs on purpose regenerates them (and says why in its commit):
#   tests/cli/byte_identical.sh build/release/apps/electrodem scenarios /tmp/bi --regenerate
# Usage: byte_identical.sh ELECTRODEM_BINARY SCENARIOS_DIR OUT_DIR [--regenerate]
set -euo pipefail
bin="$(realpath "$1")" scenarios="$(realpath "$2")" out="$3" mode="${4:-}"
digests="$(dirname "$(realpath "$0")")/byte_identical.sha256"
rm -rf "$out" && mkdir -p "$out"
out="$(realpath "$out")"
cd "$out" # relative paths only: the messages and run.json name them
export OMP_NUM_THREADS=1
fail() { echo "FAIL: $*"; exit 1; }

# runs NAME EXPECTED_EXIT ARGS...: one run into NAME/ (stderr in NAME.stderr, log NAME.log).
runs() {
  local name="$1" want="$2" rc
  shift 2
  set +e
  "$bin" run "$@" --out "$name" -q --log "$name.log" >"$name.stdout" 2>"$name.stderr"
  rc=$?
  set -e
  [ "$rc" -eq "$want" ] || fail "$name: exit $rc, expected $want: $(cat "$name.stderr")"
}

cp "$(dirname "$digests")/fixtures/quickstart_column.toml" quickstart.toml
# Particle 1 leaves the box z <= 1 at t = 0.05 s; 0 and 2 collide off-centre from t = 0.167 s.
cp "$(dirname "$digests")/fixtures/shot.toml" shot.toml
verlet=(--set 'integrator.scheme="verlet"' --set integrator.dt=1e-4)

runs quick 0 quickstart.toml --set scenario.duration=0.06
runs series3 0 quickstart.toml --set scenario.duration=0.06 --series-every 3
runs ck 0 quickstart.toml --set scenario.duration=0.06 --checkpoint-every 0.02s
runs escape 3 shot.toml "${verlet[@]}"
runs remove 0 shot.toml --set 'domain.on_exit="remove"' --checkpoint-every 0.03

# Invariant: a run resumed from its older kept checkpoint ends in the same files.
resumed() { # resumed NAME
  cp -r "$1" "$1.res"
  rm "$(ls "$1.res"/checkpoints/checkpoint_*.edc | tail -n 1)"
  "$bin" run --resume "$1.res" -q >/dev/null 2>"$1.res.stderr" ||
    fail "$1: --resume: $(cat "$1.res.stderr")"
  local f
  for f in final.csv timeseries.csv frames.pvd montage.png deposit.csv clusters.csv \
    cluster_events.csv impacts.csv $(cd "$1" && ls frames/*); do
    cmp -s "$1/$f" "$1.res/$f" || fail "$1: $f of the resumed run differs"
  done
  rm -rf "$1.res" "$1.res.stderr"
}
resumed ck
resumed remove
# Invariant: checkpoints change no other output.
for f in final.csv timeseries.csv frames.pvd montage.png deposit.csv clusters.csv cluster_events.csv \
  impacts.csv; do
  cmp -s quick/$f ck/$f || fail "--checkpoint-every changed $f"
done

# The digests of every output, the varying parts masked.
listing() {
  find . -type f ! -name 'digests.*' ! -name '*.edc' ! -name .electrodem.lock ! -name '*.toml' -print | LC_ALL=C sort |
    while read -r f; do
      case "$f" in
      *run.json) grep -v -E '"(wall_time_s|start_time|git_commit)"' "$f" ;;
      *.log | *.stdout | *.stderr) sed -E 's/^\[ *[0-9.]+ s\] //; s/wall [0-9.e+-]+ s/wall W s/' "$f" ;;
      *) cat "$f" ;;
      esac | sha256sum | sed "s|-\$|$f|"
    done
  # The resolved scenarios (the inputs are copies of the shipped ones).
  find . -name scenario.resolved.toml | LC_ALL=C sort | xargs sha256sum
}
listing >digests.now
if [ "$mode" = "--regenerate" ]; then
  cp digests.now "$digests"
  echo "wrote $digests ($(wc -l <"$digests") files)"
  exit 0
fi
[ -f "$digests" ] || fail "no $digests: run with --regenerate"
diff "$digests" digests.now >digests.diff ||
  fail "outputs differ from $digests (the lines with < are the expected ones):
$(cat digests.diff)"
echo "byte_identical: $(wc -l <digests.now) files as recorded"
