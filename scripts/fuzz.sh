#!/usr/bin/env bash
# Fuzzes the scenario parser, the --set overrides, the particle CSV reader, the field map
# readers (docs/fields.md) and the readers of a run's saved files that `electrodem analyze`
# uses (final.csv, VTP frames, frames.pvd, run.json) with libFuzzer
# (docs/bad_input.md): configures and builds the fuzz preset (clang-14, ASan + UBSan), then
# runs each target for a fixed time on a scratch copy of its seed corpus (fuzz/corpus/<name>/,
# left unmodified). Fails on any crash, sanitizer report, timeout or unexpected exception;
# the input that did it is left in the scratch folder's artifacts/ and its path printed.
# Usage: scripts/fuzz.sh [seconds per target, default 60] [target ...]
#   targets: scenario, particle_csv, overrides, field_map, analyze_inputs (default: all, one
#   after the other)
#   FUZZ_WORK=DIR   scratch folder (default build/fuzz/run; emptied first)
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"
shift || true
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then targets=(scenario particle_csv overrides field_map analyze_inputs); fi

scripts/install-deps.sh
cmake --preset fuzz >/dev/null
cmake --build --preset fuzz -j "$(nproc)"

work="${FUZZ_WORK:-build/fuzz/run}"
export ASAN_OPTIONS="halt_on_error=1:detect_leaks=1:allocator_may_return_null=0"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
export OMP_NUM_THREADS=1 # the fuzzed code paths are the same; spare the cores

status=0
for t in "${targets[@]}"; do
  case "$t" in
    # 65536: the deep-key seeds (a table header or a --set key of 15000 dotted parts, 30 KB)
    # fit, and inputs of that size are still cheap for the scenario reader.
    scenario) max_len=65536 ;;
    particle_csv) max_len=4096 ;;
    field_map) max_len=4096 ;; # the first byte picks the reader (fuzz_field_map.cpp)
    overrides) max_len=65536 ;;
    # The first byte picks the reader (fuzz_analyze_inputs.cpp); a frame of 4 particles is
    # 2 KB, so frames of a few dozen fit.
    analyze_inputs) max_len=8192 ;;
    *) echo "fuzz.sh: unknown target '$t' (scenario, particle_csv, overrides, field_map, analyze_inputs)" >&2; exit 2 ;;
  esac
  dir="$work/$t"
  rm -rf "$dir"
  mkdir -p "$dir/corpus" "$dir/artifacts"
  cp fuzz/corpus/"$t"/* "$dir/corpus/"
  echo "fuzz.sh: fuzz_$t for ${seconds}s (log: $dir/log.txt)"
  if build/fuzz/fuzz/fuzz_"$t" -max_total_time="$seconds" -max_len="$max_len" -timeout=10 \
       -print_final_stats=1 -artifact_prefix="$dir/artifacts/" "$dir/corpus" >"$dir/log.txt" 2>&1; then
    grep -E "^stat::number_of_executed_units|^stat::new_units_added|^#[0-9]+ *DONE" "$dir/log.txt" || true
  else
    status=1
    echo "fuzz.sh: fuzz_$t FAILED; the end of its log:" >&2
    tail -n 40 "$dir/log.txt" >&2
    ls "$dir/artifacts/" >&2
  fi
done
exit "$status"
