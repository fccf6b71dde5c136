#!/usr/bin/env bash
# The Python package's tests: a fresh virtualenv under target/, the package built from
# ./python into it (maturin, through pip), then pytest. Needs target/release/mctspo
# (the tests compare against the CLI); scripts/test.sh builds it first.
set -euo pipefail
cd "$(dirname "$0")/.."
venv=target/python-venv
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/python" -m pip install -q ./python pytest
"$venv/bin/python" -m pytest -q python/tests
