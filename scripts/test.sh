#!/usr/bin/env bash
# The README's test command: install dependencies, configure, build, run every test.
# Usage: scripts/test.sh [preset]   (default preset: release)
set -euo pipefail
cd "$(dirname "$0")/.."
preset="${1:-release}"
scripts/install-deps.sh
cmake --preset "$preset"
cmake --build --preset "$preset" -j "$(nproc)"
ctest --preset "$preset"
