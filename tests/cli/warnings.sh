#!/usr/bin/env bash
# ctest driver (label cli): warnings name their likely cause and the keys to change. The
# overlap warning (eps > 0.5) names the species' stiffness keys and the field; a run whose
# restarts exceed 5% of its steps is warned with the integrator keys; the quickstart as
# shipped gets neither.
# Usage: warnings.sh ELECTRODEM SCENARIOS_DIR OUT_DIR
set -euo pipefail
bin="$1" scenarios="$2" out="$3"
rm -rf "$out" && mkdir -p "$out"
fail() { echo "FAIL: $*"; exit 1; }
quick="$scenarios/quickstart.toml"
short=(--set scenario.duration=0.1 -q)
msg=$("$bin" run "$quick" --out "$out/plain" "${short[@]}" 2>&1 >/dev/null) || fail "plain: $msg"
! grep -q "warning" <<<"$msg" || fail "the quickstart is warned: $msg"
# A soft contact: the overlap passes 0.5.
msg=$("$bin" run "$quick" --out "$out/soft" "${short[@]}" --set 'species[0].kp0=1e4' \
  --set 'species[1].kp0=1e4' 2>&1 >/dev/null) || fail "soft: $msg"
for needle in "exceeds 0.5" "species.kp0" "species.youngs" "[electric] E"; do
  grep -qF -- "$needle" <<<"$msg" || fail "the overlap warning lacks '$needle': $msg"
done
# Steps reaching for a dt_max the sweeps cannot meet: several restarts per step.
msg=$("$bin" run "$quick" --out "$out/restarts" "${short[@]}" --set integrator.dt_max=0.01 \
  --set integrator.max_sweeps=3 --log "$out/restarts.log" 2>&1 >/dev/null) || fail "restarts: $msg"
for needle in "restarts in" "integrator.dt_max" "integrator.max_sweeps"; do
  grep -qF -- "$needle" <<<"$msg" || fail "the restart warning lacks '$needle': $msg"
done
grep -qF "restarts in" "$out/restarts.log" || fail "the restart warning is not in the log"
echo ok
