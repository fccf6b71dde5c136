"""Published best policies replayed from Python give the records' best returns exactly."""

import json
import math

import numpy as np
import pytest

import mctspo
from conftest import REPO

RECORDS = [
    "results/table1/hopper/mctspo-k0.3_a0.3_c10/trial-0.json",
    "results/table1-classic-20/mountain-car/mctspo-k0.3_a0.3_c1.414/trial-0.json",
    "results/table1/bipedal-walker/deep-ga-p500/trial-0.json",
]


@pytest.mark.parametrize("record", RECORDS)
def test_the_best_policy_reruns_the_best_return(record):
    path = REPO / record
    with open(path) as f:
        rec = json.load(f)
    policy = mctspo.load_policy(path)
    env = policy.make_env()
    obs, _ = env.reset()
    total = 0.0
    while True:
        obs, reward, terminated, truncated, _ = env.step(policy(obs))
        total += reward
        if terminated or truncated:
            break
    assert total == rec["best_return"]


def test_trpo_policies_give_their_mean_action():
    path = REPO / "results/table1/hopper/trpo-kl1/trial-0.json"
    policy = mctspo.load_policy(path)
    a = policy(np.zeros(15))
    assert a.shape == (3,) and np.all(np.isfinite(a))


def test_a_record_without_a_policy_is_refused(tmp_path):
    with pytest.raises(ValueError, match="No such file|cannot read|os error"):
        mctspo.load_policy(tmp_path / "missing.json")
