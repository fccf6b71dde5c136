#!/usr/bin/env bash
# Installs what is missing, then runs the whole test suite optimised (docs/design.md §4):
# the Rust tests, then the Python package's (scripts/python-test.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo test --release --workspace
cargo build --release --bin mctspo
scripts/python-test.sh
