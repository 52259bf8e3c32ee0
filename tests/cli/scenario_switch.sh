#!/usr/bin/env bash
# ctest driver (label cli): switching a law with --set. The file's keys of the
# former choice are dropped with a warning, not refused; a key of another choice given by
# --set itself, or an unknown law name, is still bad input (exit 2).
# Usage: scenario_switch.sh ELECTRODEM_BINARY SCENARIOS_DIR
set -euo pipefail
bin="$1" scenarios="$2"
fail() { echo "FAIL: $*"; exit 1; }

msg=$("$bin" check "$scenarios/example4_field_ionization.toml" --set integrator.scheme=verlet 2>&1) ||
  fail "check --set integrator.scheme=verlet: exit $?: $msg"
grep -qF 'electrodem: warning: --set integrator.scheme=verlet: integrator.scheme = "verlet" drops integrator.phi' <<<"$msg" ||
  fail "no warning naming the dropped keys: $msg"

set +e
msg=$("$bin" check "$scenarios/example4_field_ionization.toml" --set integrator.scheme=verlet \
  --set integrator.tol=1e-6 2>&1)
rc=$?
set -e
[ "$rc" -eq 2 ] || fail "--set of an implicit key with verlet: exit $rc, expected 2: $msg"
grep -qF 'integrator.tol: unknown key; got 1e-06; accepted: it applies only when integrator.scheme = "implicit"' <<<"$msg" ||
  fail "the message lacks the choice the key belongs to: $msg"

set +e
msg=$("$bin" check "$scenarios/quickstart.toml" --set contact.friction=sticky 2>&1)
rc=$?
set -e
[ "$rc" -eq 2 ] || fail "unknown friction law: exit $rc, expected 2"
grep -qF 'accepted: one of "stick_slip", "cundall_strack", "none", "mindlin"' <<<"$msg" ||
  fail "the message lacks the registered names: $msg"
echo "scenario_switch.sh: ok"
