#!/usr/bin/env bash
# Installs what is missing, then runs the whole test suite optimised (docs/design.md §4).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo test --release --workspace
