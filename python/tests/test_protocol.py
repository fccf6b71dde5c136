"""The protocol from Python: charges, records and refusals as the harness makes them,
and the records read by `mctspo table` beside the harness's runs."""

import csv
import json

import numpy as np
import pytest

import mctspo
from conftest import run_cli


def episodes(env, n, action):
    for _ in range(n):
        env.reset()
        while True:
            _, _, te, tr, _ = env.step(action)
            if te or tr:
                break


def read(path):
    with open(path) as f:
        return json.load(f)


def test_a_spent_budget_is_complete_and_reset_past_it_is_refused(tmp_path):
    trial = mctspo.Trial(env="mountain-car", budget=1000, count="nominal", trial=3,
                         algo="my-method", config="lr1e-3", out=tmp_path, settings={"lr": 1e-3})
    with trial as env:
        episodes(env, 10, np.array([0.5]))
        assert env.env_steps == 1000 and env.exhausted
        with pytest.raises(mctspo.BudgetExhausted):
            env.reset()
    rec = read(trial.record_path)
    assert trial.record_path.endswith("mountain-car/my-method-lr1e-3/trial-3.json")
    assert rec["status"] == "complete" and rec["env_steps"] == 1000 and rec["episodes"] == 10
    assert rec["algo"] == "my-method" and rec["config"]["lr"] == 1e-3 and rec["config"]["power"] == 0.0015
    # One horizon (100) of 0.5/1000 per step.
    assert rec["best_return"] == sum([-0.5 / 1000] * 100)


def test_budget_exhausted_ends_the_block_cleanly(tmp_path):
    trial = mctspo.Trial(env="acrobot", budget=250, algo="rs", out=tmp_path)
    with trial as env:
        while True:
            env.reset()
            env.step(np.zeros(1))
    rec = read(trial.record_path)
    # Three episodes of one step each, charged a horizon each under nominal.
    assert (rec["status"], rec["env_steps"], rec["real_env_steps"], rec["episodes"]) == ("complete", 300, 3, 3)
    assert rec["best_return"] is None


def test_real_count_charges_the_steps_that_ran(tmp_path):
    trial = mctspo.Trial(env="acrobot", budget=200, count="real", algo="rs", out=tmp_path, y_goal=-2)
    with trial as env:
        for _ in range(200):
            env.reset()
            env.step(np.zeros(1))
    rec = read(trial.record_path)
    assert (rec["env_steps"], rec["episodes"], rec["best_reached_goal"]) == (200, 200, True)
    assert rec["first_goal_env_steps"] == 1
    assert trial.record_path.split("/")[-3] == "acrobot@y_goal=-2"


def test_an_exception_is_a_failed_record_with_its_message(tmp_path):
    trial = mctspo.Trial(env="hopper", budget=10_000, algo="rs", out=tmp_path)
    with pytest.raises(ZeroDivisionError):
        with trial as env:
            env.reset()
            1 / 0
    rec = read(trial.record_path)
    assert rec["status"] == "failed" and rec["error"] == "ZeroDivisionError: division by zero"


def test_a_clean_exit_before_the_budget_is_failed_not_running(tmp_path):
    trial = mctspo.Trial(env="hopper", budget=10_000, algo="rs", out=tmp_path)
    with pytest.raises(RuntimeError, match="stopped after 500 of its 10000"):
        with trial as env:
            episodes(env, 1, np.zeros(3))
    assert read(trial.record_path)["status"] == "failed"


def test_names_and_budgets_are_checked(tmp_path):
    with pytest.raises(ValueError, match="algorithm of the harness"):
        mctspo.Trial(env="hopper", budget=10, algo="mctspo", out=tmp_path)
    with pytest.raises(ValueError, match="budget=0"):
        mctspo.Trial(env="hopper", budget=0, algo="x", out=tmp_path)
    with pytest.raises(ValueError, match="count"):
        mctspo.Trial(env="hopper", budget=10, algo="x", count="some", out=tmp_path)
    # A complete record of another plan is not overwritten unless asked; one of the
    # same plan is run again (as `mctspo run` does).
    with mctspo.Trial(env="acrobot", budget=100, algo="x", out=tmp_path) as env:
        episodes(env, 1, np.zeros(1))
    with pytest.raises(ValueError, match="complete record of another plan"):
        mctspo.Trial(env="acrobot", budget=200, algo="x", out=tmp_path)
    mctspo.Trial(env="acrobot", budget=100, algo="x", out=tmp_path).fail("test")
    mctspo.Trial(env="acrobot", budget=200, algo="x", out=tmp_path, overwrite=True).fail("test")


def test_python_runs_print_in_one_table_with_the_harness(tmp_path, mctspo_bin):
    run_cli(mctspo_bin, "run", "--env", "mountain-car", "--algo", "mctspo", "--steps", "2000",
            "--seed", "0", "--threads", "1", "--quiet", "--out", tmp_path)
    for k in range(2):
        with mctspo.Trial(env="mountain-car", budget=2000, trial=k, algo="random-search", out=tmp_path) as env:
            rng = np.random.default_rng(k)
            while True:
                env.reset()
                while True:
                    _, _, te, tr, _ = env.step(rng.uniform(-1, 1, 1))
                    if te or tr:
                        break
    table = run_cli(mctspo_bin, "table", tmp_path).stdout
    assert "random-search" in table and "mctspo" in table
    with open(tmp_path / "mountain-car/random-search-default/trial-1.csv") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["env", "algo", "config", "trial", "env_steps", "episodes", "best_return", "wall_s"]
    assert rows[-1][4] == "2000"


def test_run_is_the_clis_run(tmp_path, mctspo_bin):
    rec = mctspo.run(env="acrobot", algo="deep-ga", steps=3000, seed=1, threads=1,
                     out=tmp_path / "py", population=20)
    run_cli(mctspo_bin, "run", "--env", "acrobot", "--algo", "deep-ga", "--population", "20",
            "--steps", "3000", "--seed", "1", "--threads", "1", "--quiet", "--out", tmp_path / "cli")
    cli = read(tmp_path / "cli/acrobot/deep-ga-p20/trial-1.json")
    for key in ["best_return", "env_steps", "episodes", "config", "best_policy", "status"]:
        assert rec[key] == cli[key], key
    with pytest.raises(ValueError, match="not an algorithm"):
        mctspo.run(env="acrobot", algo="nope", out=tmp_path)


def test_bad_values_say_the_clis_message_after_their_python_names(tmp_path, mctspo_bin):
    def cli_why(*flag):
        """The reason of `mctspo run`'s error line, without the flag's name."""
        line = run_cli(mctspo_bin, "run", "--env", "acrobot", "--algo", "mctspo", *flag,
                       "--out", tmp_path / "cli", check=False).stderr.splitlines()[0]
        # clap: `error: invalid value '0' for '--threads <THREADS>': WHY`; ours: `error: --steps 0: WHY`.
        return line.split("': ", 1)[1] if "invalid value" in line else line.split(": ", 2)[2]

    steps, workers = cli_why("--steps", "0"), cli_why("--threads", "0")
    every = cli_why("--checkpoint-every=-1")
    assert steps.startswith("expected a whole number of env steps"), steps
    cases = [
        (lambda: mctspo.Trial(env="acrobot", budget=0, algo="x", out=tmp_path), f"budget=0: {steps}"),
        (lambda: mctspo.run(env="acrobot", algo="mctspo", steps=0, out=tmp_path), f"steps=0: {steps}"),
        (lambda: mctspo.run(env="acrobot", algo="mctspo", threads=0, out=tmp_path), f"threads=0: {workers}"),
        (lambda: mctspo.vector.make("acrobot", num_envs=2, num_threads=0), f"num_threads=0: {workers}"),
        (lambda: mctspo.run(env="acrobot", algo="mctspo", checkpoint_every=-1, out=tmp_path),
         f"checkpoint_every=-1: {every}"),
    ]
    for make, message in cases:
        with pytest.raises(ValueError) as e:
            make()
        assert str(e.value) == message
    assert not (tmp_path / "acrobot").exists() and not (tmp_path / "cli").exists()


def test_a_second_process_on_a_running_trial_is_refused_and_a_dead_holders_claim_is_taken(tmp_path):
    import os
    import signal
    import subprocess
    import sys


    holder = subprocess.Popen(
        [sys.executable, "-c", (
            "import sys, time, mctspo\n"
            f"t = mctspo.Trial(env='mountain-car', budget=1000, algo='held', out={str(tmp_path)!r})\n"
            "print('holding', flush=True)\n"
            "time.sleep(600)\n"
        )],
        stdout=subprocess.PIPE, text=True,
    )
    try:
        assert holder.stdout.readline().strip() == "holding"
        with pytest.raises(RuntimeError, match="is being run by another process"):
            mctspo.Trial(env="mountain-car", budget=1000, algo="held", out=str(tmp_path))
    finally:
        os.kill(holder.pid, signal.SIGKILL)
        holder.wait()
    claim = tmp_path / "mountain-car" / "held-default" / "trial-0.claim"
    assert claim.exists(), "SIGKILL leaves the claim behind"
    # Its holder is a process of this host that is gone: the claim is taken over.
    t = mctspo.Trial(env="mountain-car", budget=1000, algo="held", out=str(tmp_path))
    t.fail("done")
    assert not claim.exists()
