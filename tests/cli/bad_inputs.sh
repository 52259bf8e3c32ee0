#!/usr/bin/env bash
# ctest driver (label cli): every class of bad input in docs/bad_input.md through the CLI.
# Each must exit 2 (bad input): never 0, never 3 (numerical failure), never a signal or a
# hang; its message's first line must name the file at fault (the scenario, the CSV, or the
# --set override, which the messages name in place of the file: docs/scenario.md).
# Usage: bad_inputs.sh ELECTRODEM_BINARY BAD_INPUTS_DIR OUT_DIR
set -uo pipefail
bin="$1" dir="$2" out="$3"
rm -rf "$out" && mkdir -p "$out"
failures=0

# The base scenario is valid: the checks below can tell a rejected input from a broken CLI.
"$bin" check "$dir/base.toml" >/dev/null || { echo "FAIL: check base.toml: exit $?"; exit 1; }

# expect_bad NAME-IN-MESSAGE SUBCOMMAND FILE [ARGS...]
expect_bad() {
  local want="$1" cmd="$2" file="$3"
  shift 3
  local msg rc extra=()
  if [ "$cmd" = run ]; then extra=(--out "$out/${file%.*}" -q); fi
  msg=$(timeout 60 "$bin" "$cmd" "$dir/$file" "${extra[@]}" "$@" 2>&1 >/dev/null)
  rc=$?
  local first="${msg%%$'\n'*}"
  if [ "$rc" -ne 2 ]; then
    echo "FAIL: $cmd $file $*: exit $rc, expected 2; message: $first"
    failures=$((failures + 1))
  elif ! grep -qF -- "$want" <<<"$first"; then
    echo "FAIL: $cmd $file $*: the message does not name '$want': $first"
    failures=$((failures + 1))
  elif [ "${#first}" -gt 2000 ]; then # values are cut at 200 characters
    echo "FAIL: $cmd $file $*: a message of ${#first} characters: ${first:0:300}..."
    failures=$((failures + 1))
  else
    echo "ok: $cmd $file $*: exit 2: $first"
  fi
  if [ -e "$out/${file%.*}" ]; then
    echo "FAIL: $cmd $file $*: bad input left an output folder behind"
    failures=$((failures + 1))
  fi
}

for f in toml_syntax wrong_type negative_radius nan_value inf_value huge_count huge_count_float \
  huge_count_in_range overlap_inline behind_wall empty binary_junk unknown_key \
  unknown_key_scenario does_not_exist name_escape deep_header rsa_tiny_radius too_many_frames; do
  expect_bad "$f.toml" check "$f.toml"
done
for c in missing_column non_numeric nan negative_radius unknown_species empty bad_sign inner_blank; do
  expect_bad "csv_$c.csv" check "csv_$c.toml"
done
# What is not a regular file is named as what it is (a directory was "empty CSV"
# or "missing required key"; /dev/zero read until the memory ran out; a FIFO hung).
expect_bad "csv_directory.toml: particles.csv: " check csv_directory.toml
expect_bad "is a directory" check csv_directory.toml
expect_bad "/dev/zero: is a character device" check csv_dev_zero.toml
# expect_bad_path WANT PATH: check PATH (not in the bad-inputs folder).
expect_bad_path() {
  local msg rc first
  msg=$(timeout 60 "$bin" check "$2" 2>&1 >/dev/null)
  rc=$?
  first="${msg%%$'\n'*}"
  if [ "$rc" -ne 2 ] || ! grep -qF -- "$1" <<<"$first"; then
    echo "FAIL: check $2: exit $rc, expected 2 and '$1'; message: ${first:0:300}"
    failures=$((failures + 1))
  else
    echo "ok: check $2: exit 2: $first"
  fi
}
expect_bad_path "scenario file: $dir: is a directory" "$dir"
expect_bad_path "scenario file: /dev/zero: is a character device" /dev/zero
mkfifo "$out/fifo.toml" && expect_bad_path "fifo.toml: is a FIFO" "$out/fifo.toml"
# A 1e6-element array under an unknown key: the message shows its first 200 characters.
{
  cat "$dir/base.toml"
  printf 'x = ['
  for ((k = 0; k < 1000; ++k)); do printf '1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, '; done
  printf '1]\n'
} >"$out/long_array.toml"
expect_bad_path "bytes in all); accepted: the keys of [particles.inline[0]]" "$out/long_array.toml"
# run reports the same, before it writes anything.
for f in toml_syntax overlap_inline csv_nan; do
  expect_bad "$f" run "$f.toml"
done
# Bad --set overrides: the message names the override.
for s in "nokey" "=1" "scenario.duration" "scenario.duration=-1" "scenario.duration=abc" \
  "scenario.duration=[1," "species[5].density=1" "species[99999999999999999999].density=1" \
  "species=3" "scenario.nonsense=1" "particles.inline[0].radius=nan" \
  "new_section.key=1" "species[0.density=1" "species]0[.density=1" "scenario.output_interval=1e-7" \
  "scenario.name=../../escaped" "$(printf 'a%.0s.' {1..15000})a=1"; do
  expect_bad "--set" check base.toml --set "$s"
done
expect_bad "--set species[0.density=1: malformed key path at character 10" check base.toml \
  --set "species[0.density=1"
# One key set twice, in two spellings: refused naming both (the later one won silently).
expect_bad "--set species.0.density=3000: species[0].density is set twice (also by --set species[0].density=1000)" \
  check base.toml --set "species[0].density=1000" --set "species.0.density=3000"
# A mass of 0 in a packing names the member, its species and density, and the radius.
expect_bad "rsa_tiny_radius.toml:8: particles.rsa[0].members[0]: species \"a\" (density 2000 kg/m^3), radius 1e-300 m" \
  check rsa_tiny_radius.toml
# The same for a feed's member, by check (it passed) and by run (it failed once the run had
# written its folder, naming only "particle 0").
for cmd in check run; do
  expect_bad "feed_tiny_radius.toml:8: feed[0].members[0]: species \"a\" (density 2000 kg/m^3), radius 1e-300 m" \
    "$cmd" feed_tiny_radius.toml
done
# A field map's own checks (a spacing of 0) name the map's file after the key.
expect_bad "field_map_spacing_0.toml:13: electric.E_map: $(cd "$dir" && pwd)/field_map_spacing_0.vti: field map spacing along x must be finite and > 0, got 0" \
  check field_map_spacing_0.toml
# The output folder is out/<name> (without --out): a name that would leave out/ is refused,
# by run too, before anything is written.
expect_bad "name_escape.toml:2: scenario.name: not a valid name" run name_escape.toml
# [domain] on_exit and periodic, and a wall across a periodic axis.
expect_bad "domain_on_exit.toml:16: domain.on_exit: unknown value; got 'wrap'" check domain_on_exit.toml
expect_bad "domain_periodic_axis.toml:16: domain.periodic[1]: unknown axis; got 'q'" check domain_periodic_axis.toml
expect_bad "wall_cuts_periodic.toml:15: walls[0].normal: a wall cannot cut the periodic axis y" \
  check wall_cuts_periodic.toml
# Resources (docs/failures.md "Memory and packing work"): refused before anything is allocated.
expect_bad "rsa_jammed.toml:8: particles.rsa[0]: 50000 spheres of radius 0.04 m would fill" \
  check rsa_jammed.toml
for cmd in check run; do
  expect_bad "too_much_memory.toml: the run needs about 2.4e+08 GB of memory" "$cmd" \
    too_much_memory.toml
done
expect_bad "feed_huge_rate.toml: the run needs about 6.5e+18 GB of memory" check feed_huge_rate.toml

# Accepted, not bad input: blanks around a --set key, a CSV with a UTF-8 byte order mark, a
# wall normal whose length overflows a double, feed directions whose squares underflow.
for args in "base.toml --set ' scenario.duration = 0.1 '" csv_bom.toml wall_big_normal.toml \
  feed_tiny_direction.toml; do
  eval "timeout 60 \"$bin\" check \"$dir\"/$args" >/dev/null 2>&1
  rc=$?
  if [ "$rc" -ne 0 ]; then
    echo "FAIL: check $args: exit $rc, expected 0"
    failures=$((failures + 1))
  else
    echo "ok: check $args: exit 0"
  fi
done

# Accepted, not bad input: finite positions 2e308 apart (their span overflows a double).
# This once made the cell list's grid size NaN (exit 3); it must check and run.
for cmd in check run; do
  timeout 120 "$bin" "$cmd" "$dir/far_apart.toml" --set scenario.duration=0.001 \
    $([ "$cmd" = run ] && echo "--out $out/far_apart -q") >/dev/null 2>&1
  rc=$?
  if [ "$rc" -ne 0 ]; then
    echo "FAIL: $cmd far_apart.toml: exit $rc, expected 0"
    failures=$((failures + 1))
  else
    echo "ok: $cmd far_apart.toml: exit 0"
  fi
done

[ "$failures" -eq 0 ] || { echo "$failures failure(s)"; exit 1; }
echo "all bad inputs rejected with exit 2"
