#!/usr/bin/env bash
# Installs what is missing, then runs the whole test suite optimised (docs/design.md §4):
# the Rust tests, then the Python package's pytest suite in a fresh virtualenv under
# target/ (the package built from ./python by maturin through pip; the tests compare
# against target/release/mctspo, built first).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo test --release --workspace
cargo build --release --bin mctspo
venv=target/python-venv
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
# moviepy: what gymnasium's RecordVideo writes with (the render tests wrap every task).
"$venv/bin/python" -m pip install -q ./python pytest moviepy
"$venv/bin/python" -m pytest -q python/tests
