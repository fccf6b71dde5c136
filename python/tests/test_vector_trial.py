"""A vectorised method on the protocol: `mctspo.Trial(..., num_envs=N)`. The record
depends on the actions alone (the same twice, on any thread count), N = 1 writes the
single-env trial's bytes, and the budget cap charges the sub-episodes in flight."""

import json

import numpy as np
import pytest

import mctspo


def run_trial(out, num_envs, num_threads=1, budget=3000, count="real", actions_seed=0):
    rng = np.random.default_rng(actions_seed)
    trial = mctspo.Trial(env="mountain-car", budget=budget, algo="vec", count=count,
                         out=str(out), num_envs=num_envs, num_threads=num_threads)
    with trial as env:
        env.reset()
        while True:
            env.step(rng.uniform(-1, 1, (num_envs, 1)))
    return trial


def timeless(path):
    """A record's JSON and curve CSV without the wall-clock fields."""
    record = json.loads(open(path).read())
    record.pop("wall_s")
    rows = open(path.replace(".json", ".csv")).read().splitlines()
    curve = [",".join(r.split(",")[:-1]) for r in rows]
    return record, curve


def test_a_vector_trial_gives_the_same_record_twice_on_any_thread_count(tmp_path):
    a = run_trial(tmp_path / "a", 8)
    b = run_trial(tmp_path / "b", 8, num_threads=2)
    ra, rb = timeless(a.record_path), timeless(b.record_path)
    assert ra == rb
    assert ra[0]["status"] == "complete" and ra[0]["env_steps"] >= 3000


def test_one_sub_env_writes_the_single_env_trials_bytes(tmp_path):
    vec = run_trial(tmp_path / "v", 1, budget=1234)
    rng = np.random.default_rng(0)
    single = mctspo.Trial(env="mountain-car", budget=1234, algo="vec", count="real", out=str(tmp_path / "s"))
    with single as env:
        env.reset()
        while True:
            _, _, te, tr, _ = env.step(rng.uniform(-1, 1, (1,)))
            if te or tr:
                env.reset()
                rng.uniform(-1, 1, (1,))  # the action the vector's autoreset step ignores
    assert timeless(vec.record_path) == timeless(single.record_path)


def test_at_the_cap_the_sub_episodes_in_flight_are_charged_and_a_step_is_refused(tmp_path):
    # Nominal: every episode, finished or abandoned, is charged one horizon (100).
    trial = mctspo.Trial(env="mountain-car", budget=250, algo="vec", out=str(tmp_path), num_envs=4)
    env = trial.env
    env.reset()
    for _ in range(100):  # every sub-episode ends at the horizon on the same step
        env.step(np.zeros((4, 1)))
    assert env.env_steps == 400 and env.exhausted
    with pytest.raises(mctspo.BudgetExhausted):
        env.step(np.zeros((4, 1)))
    trial.finish()
    assert trial.record["episodes"] == 4
    # Ended by the cap in the middle of the other sub-episodes: they are charged.
    trial = mctspo.Trial(env="mountain-car", budget=150, algo="vec2", out=str(tmp_path), num_envs=2)
    env = trial.env
    env.reset()
    steps = 0
    while not env.exhausted:
        env.step(np.array([[0.0], [1.0]]) if steps < 5 else np.zeros((2, 1)))
        steps += 1
    trial.finish()
    r = trial.record
    assert r["env_steps"] >= 200 and r["status"] == "complete"


def test_a_left_out_sub_env_is_not_stepped_charged_or_reset(tmp_path):
    trial = mctspo.Trial(env="mountain-car", budget=10_000, algo="vec", count="real",
                         out=str(tmp_path), num_envs=2)
    env = trial.env
    obs, _ = env.reset()
    first = obs.copy()
    for _ in range(10):
        obs, rewards, te, tr, _ = env.step(np.ones((2, 1)), active=np.array([True, False]))
        assert rewards[1] == 0.0 and not te[1] and not tr[1]
    np.testing.assert_array_equal(obs[1], first[1])
    assert not np.array_equal(obs[0], first[0])
    trial.fail("done")
    assert trial.record["real_env_steps"] == 10  # sub-env 0's abandoned episode alone


def test_the_cma_es_example_runs_on_the_protocol_and_table_reads_it(tmp_path, mctspo_bin):
    import subprocess
    import sys

    from conftest import REPO

    subprocess.run(
        [sys.executable, str(REPO / "examples/python/cma_es.py"), "--env", "mountain-car",
         "--budget", "3e4", "--out", str(tmp_path)],
        check=True, capture_output=True, text=True,
    )
    record = json.loads((tmp_path / "mountain-car/cma-es-linear_s0.5/trial-0.json").read_text())
    assert record["status"] == "complete" and record["env_steps"] >= 30_000
    table = subprocess.run([str(mctspo_bin), "table", str(tmp_path)], check=True, capture_output=True, text=True)
    assert "cma-es" in table.stdout
