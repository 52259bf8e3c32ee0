#!/usr/bin/env bash
# ctest driver (label cli): induction charging and lift-off (scenarios/induction_liftoff.toml).
# A conducting sphere on a grounded electrode takes q_ind = 1.645 (4 pi eps0 a^2 E) and lifts
# off where the electric force on it beats its weight: at sqrt(mg / (1.645 4 pi eps0 a^2)) =
# 4.71 kV/cm with the force q E on the point charge alone, and where q E - q^2 / (16 pi eps0
# a^2) (its image, [coulomb] grounded_substrate) does at 6.15 kV/cm. 2% below each it stays,
# 2% above it is off the electrode (its centre above 2 a) after 0.1 s.
# Usage: liftoff.sh ELECTRODEM_BINARY SCENARIOS_DIR OUT_DIR
set -euo pipefail
bin="$1" scenarios="$2" out="$3"
rm -rf "$out" && mkdir -p "$out"
fail() { echo "FAIL: $*"; exit 1; }
images=(--set coulomb.enabled=true --set 'coulomb.images="grounded_substrate"'
  --set analysis.substrate_wall=0)
height() { # height NAME E [options]: the sphere's centre at the end [m]
  local name=$1 e=$2
  shift 2
  "$bin" run "$scenarios/induction_liftoff.toml" --set "electric.E=[$e,0.0,0.0]" "$@" \
    --out "$out/$name" -q >/dev/null || fail "$name: the run failed"
  tail -n 1 "$out/$name/final.csv" | cut -d, -f4
}
above() { awk -v x="$1" 'BEGIN { exit !(x > 0.0005) }'; } # 2 a
above "$(height stays 4.62e5)" && fail "at 4.62 kV/cm (2% below 4.71) the sphere lifted off"
above "$(height lifts 4.80e5)" || fail "at 4.80 kV/cm (2% above 4.71) the sphere stayed"
above "$(height stays_images 6.03e5 "${images[@]}")" &&
  fail "with images at 6.03 kV/cm (2% below 6.15) the sphere lifted off"
above "$(height lifts_images 6.27e5 "${images[@]}")" ||
  fail "with images at 6.27 kV/cm (2% above 6.15) the sphere stayed"
echo ok
