"""pycma's CMA-ES on the paper's protocol, through the vector trial: a linear policy
(action = clip(W obs + b, -1, 1); the paper's MLP has some 5,000 parameters, past what
full-covariance CMA-ES handles), one candidate per sub-env, each evaluated by one episode
of the task's fixed start. The sub-envs whose episode ended wait (`active`) until the
generation's slowest has ended, so no episode is run that CMA-ES does not read.

    python examples/python/cma_es.py --env mountain-car --budget 5e6 --trial 0 --out results/cma-es

Writes `<out>/<env>/cma-es-<config>/trial-<k>.json` (nominal charging, as MCTSPO and
Deep GA are charged), which `mctspo table <out>` reads beside the harness's runs.
Needs `pip install cma`."""

from __future__ import annotations

import argparse

import cma  # type: ignore[import-untyped]  # pycma ships no types
import numpy as np

import mctspo


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--env", default="mountain-car")
    p.add_argument("--budget", default="5e6", help="env steps, charged one horizon per episode")
    p.add_argument("--trial", type=int, default=0, help="the trial index, also CMA-ES's seed")
    p.add_argument("--sigma", type=float, default=0.5, help="CMA-ES's initial step size")
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--out", default="results/cma-es")
    a = p.parse_args(argv)
    info = mctspo.make(a.env).info
    obs_dim, act_dim = info.obs_dim, info.act_dim
    dim = (obs_dim + 1) * act_dim
    popsize = 4 + int(3 * np.log(dim))
    settings = {"policy": "linear", "sigma0": a.sigma, "popsize": popsize}
    trial = mctspo.Trial(
        env=a.env, budget=a.budget, trial=a.trial, algo="cma-es", config=f"linear_s{a.sigma:g}",
        settings=settings, out=a.out, overwrite=True, num_envs=popsize, num_threads=a.threads,
    )
    es = cma.CMAEvolutionStrategy(np.zeros(dim), a.sigma, {"popsize": popsize, "seed": a.trial + 1, "verbose": -9})
    with trial as env:
        assert isinstance(env, mctspo.protocol.TrialVectorEnv)
        while True:
            candidates = np.array(es.ask())
            weights = candidates.reshape(popsize, act_dim, obs_dim + 1)
            obs, _ = env.reset()
            returns = np.zeros(popsize)
            running = np.ones(popsize, dtype=bool)
            while running.any():
                actions = np.einsum("nao,no->na", weights[:, :, :obs_dim], obs) + weights[:, :, obs_dim]
                obs, rewards, terminated, truncated, _ = env.step(np.clip(actions, -1, 1), active=running)
                returns += rewards
                running &= ~(terminated | truncated)
            es.tell(list(candidates), list(-returns))  # CMA-ES minimises
    record = trial.record
    assert record is not None, "the trial ended without its record"
    print(f"record={trial.record_path} best_return={record['best_return']}")


if __name__ == "__main__":
    main()
