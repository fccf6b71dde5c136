"""Basic random search (Mania, Guy and Recht 2018, "Simple random search provides a
competitive approach to reinforcement learning", Algorithm 1, V1) on a linear policy,
numpy only, run through mctspo's protocol: its records land in `mctspo table DIR` as the
algorithm `random-search`.

    python examples/python/random_search.py --env hopper --steps 2e7 --trial 0 --out results/python
"""

import argparse

import numpy as np

import mctspo


def episode_return(env, policy):
    """One episode of the linear policy; BudgetExhausted ends the trial."""
    obs, _ = env.reset()
    total = 0.0
    while True:
        obs, reward, terminated, truncated, _ = env.step(policy @ obs)
        total += reward
        if terminated or truncated:
            return total


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env", required=True, help="a task name of `mctspo envs` (hopper, mountain-car, ...)")
    p.add_argument("--steps", default=None, help="budget in charged env steps (default: the paper's, 5e6 classic, 2e7 MuJoCo)")
    p.add_argument("--trial", type=int, default=0, help="trial index; also the seed")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--step-size", type=float, default=0.02, help="alpha")
    p.add_argument("--directions", type=int, default=8, help="N, directions per iteration")
    p.add_argument("--noise", type=float, default=0.03, help="nu, the exploration noise")
    a = p.parse_args()

    info = mctspo.make(a.env).info
    budget = a.steps or (2e7 if info.family == "mujoco" else 5e6)
    settings = {"step_size": a.step_size, "directions": a.directions, "noise": a.noise}
    config = f"a{a.step_size:g}_n{a.directions}_nu{a.noise:g}"
    rng = np.random.default_rng(a.trial)
    policy = np.zeros((info.act_dim, info.obs_dim))
    trial = mctspo.Trial(env=a.env, budget=budget, trial=a.trial, algo="random-search",
                         config=config, settings=settings, out=a.out, overwrite=True)
    with trial as env:
        while True:
            deltas = rng.standard_normal((a.directions, *policy.shape))
            plus = np.array([episode_return(env, policy + a.noise * d) for d in deltas])
            minus = np.array([episode_return(env, policy - a.noise * d) for d in deltas])
            policy += a.step_size / a.directions * np.tensordot(plus - minus, deltas, axes=1)
    record = trial.record
    assert record is not None, "the trial ended without its record"
    print(f"record={trial.record_path} best_return={record['best_return']}")


if __name__ == "__main__":
    main()
