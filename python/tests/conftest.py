"""Shared fixtures: the repository, the CLI binary the tests compare against."""

import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def mctspo_bin() -> pathlib.Path:
    """The `mctspo` binary of this tree (scripts/test.sh builds it first)."""
    path = pathlib.Path(os.environ.get("MCTSPO_BIN", REPO / "target" / "release" / "mctspo"))
    if not path.exists():
        raise RuntimeError(f"{path} is missing: build it with `cargo build --release` first")
    return path


def run_cli(binary, *args, check=True) -> subprocess.CompletedProcess:
    return subprocess.run([str(binary), *map(str, args)], capture_output=True, text=True, check=check)
