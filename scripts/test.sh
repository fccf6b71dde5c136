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
# moviepy: what gymnasium's RecordVideo writes with (the render tests wrap every task);
# mypy: the examples type-check against the extension's stubs (mctspo/_mctspo.pyi).
"$venv/bin/python" -m pip install -q ./python pytest moviepy mypy cma
"$venv/bin/python" -m pytest -q python/tests
"$venv/bin/python" -m mypy --check-untyped-defs examples/python
# The gymnasium floor pyproject declares, in a venv of its own: the import and env tests.
floor=$(sed -n 's/.*"gymnasium>=\([0-9.]*\)".*/\1/p' python/pyproject.toml)
fvenv=target/python-venv-gymnasium-$floor
[ -x "$fvenv/bin/python" ] || python3 -m venv "$fvenv"
"$fvenv/bin/python" -m pip install -q "gymnasium==$floor.*" ./python pytest
"$fvenv/bin/python" -m pytest -q python/tests/test_envs.py python/tests/test_vector.py python/tests/test_state.py
