"""An episode stepped from Python gives, bit for bit, what `mctspo rollout` prints for
the same actions, on every task."""

import csv

import numpy as np
import pytest

import mctspo
from conftest import run_cli

TASKS = list(mctspo.GYM_IDS.values())


def actions_for(task: str, steps: int, act_dim: int) -> np.ndarray:
    # Fixed, varied actions, some beyond the action box (the tasks clip them).
    rng = np.random.default_rng(abs(hash(task)) % 2**32)
    return rng.uniform(-1.3, 1.3, size=(steps, act_dim))


@pytest.mark.parametrize("task", TASKS)
def test_python_steps_equal_the_rollout_command(task, tmp_path, mctspo_bin):
    env = mctspo.make(task)
    steps = min(env.horizon, 120)
    acts = actions_for(task, steps, env.info.act_dim)
    path = tmp_path / "actions.csv"
    with open(path, "w") as f:
        f.write(",".join(f"a{i}" for i in range(acts.shape[1])) + "\n")
        for row in acts:
            f.write(",".join(repr(float(x)) for x in row) + "\n")
    out = tmp_path / "rollout.csv"
    run_cli(mctspo_bin, "rollout", "--env", task, "--actions", path, "--out", out)
    with open(out) as f:
        rows = list(csv.DictReader(f))
    od = env.info.obs_dim
    obs, _ = env.reset()
    assert [float(rows[0][f"obs{i}"]) for i in range(od)] == obs.tolist()
    for t, row in enumerate(rows[1:]):
        obs, reward, terminated, truncated, _ = env.step(acts[t])
        assert obs.tolist() == [float(row[f"obs{i}"]) for i in range(od)], f"step {t + 1}"
        assert reward == float(row["reward"]), f"step {t + 1}"
        assert (terminated or truncated) == (row["done"] == "1")
        assert truncated == (row["truncated"] == "1")
    # The rollout ran as far as Python did.
    assert len(rows) - 1 == (t + 1)
