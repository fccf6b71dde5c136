#!/usr/bin/env bash
# The CI sweep: every algorithm family at its default on mountain-car and hopper, at the
# quick preset's budgets (about 3 minutes on 2 cores). `.ci/run` checks a fresh one
# against ci/thresholds.csv and ci/baseline; scripts/refresh-ci-baseline.sh records one
# as ci/baseline. Usage: scripts/ci-sweep.sh OUT_DIR (needs target/release/mctspo).
set -euo pipefail
out="$(realpath -m "${1:?usage: scripts/ci-sweep.sh OUT_DIR}")"
cd "$(dirname "$0")/.."
target/release/mctspo sweep --preset quick --envs mountain-car,hopper --out "$out"
