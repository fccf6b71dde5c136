"""The harness's own `mctspo run` from Python."""

from __future__ import annotations

import json
from typing import Any

from . import _mctspo
from .envs import task_params


def _text(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float) and value.is_integer() and abs(value) >= 1e6:
        return repr(int(value))
    return str(value)


def run(
    env: str,
    algo: str,
    out: str,
    steps: Any = None,
    count: str = "nominal",
    seed: int = 0,
    trial: int | None = None,
    threads: int = 1,
    checkpoint_every: float = 60.0,
    rerun_mismatched: bool = False,
    model: str | None = None,
    params: dict | None = None,
    **settings: Any,
) -> dict:
    """Runs one (env, algo, settings, trial) to its budget, exactly as `mctspo run`
    does (same files, claim, checkpoints and record), with the GIL released; returns the
    record as a dict. Algorithm settings are the CLI's flags as keyword arguments with
    `_` for `-` (`k=0.3, alpha=0.3`, `max_kl=1`); task parameters go in `params`.
    Ctrl-C stops the run as SIGINT stops the CLI (a checkpoint, the record left
    `running`; the same call resumes it) and raises KeyboardInterrupt."""
    pairs = task_params(env, params or {})
    flags = [(key.replace("_", "-"), _text(value)) for key, value in settings.items()]
    path = _mctspo.run(
        env, pairs, model, algo, flags, None if steps is None else _text(steps), count,
        int(seed), None if trial is None else int(trial), int(threads), str(out),
        float(checkpoint_every), bool(rerun_mismatched),
    )
    with open(path) as f:
        return json.load(f)
