"""`python -m mctspo.bench`: env steps per second of random actions through the vector
env (N sub-envs on T threads), beside the Rust task layer's own figure (`mctspo bench
--what env`) measured in the same run, and beside gymnasium's own MuJoCo envs and
envpool's where they are installed. One `key=value` line per measurement."""

from __future__ import annotations

import argparse
import time

import numpy as np

from . import _mctspo
from . import vector

TASKS = ["acrobot", "hopper", "hopper-gym", "ant", "ant-gym"]
GYMNASIUM = {"hopper-gym": "Hopper-v5", "ant-gym": "Ant-v5"}


def _actions(n: int, act_dim: int, batches: int = 64) -> np.ndarray:
    # Drawn before the clock starts, so the figure is the env's, not the generator's.
    return np.random.default_rng(0).uniform(-1, 1, size=(batches, n, act_dim))


def vector_rate(task: str, n: int, threads: int, seconds: float) -> float:
    env = vector.make(task, num_envs=n, num_threads=threads, copy=False)
    env.reset()
    acts = _actions(n, env.info.act_dim)
    steps, i, t0 = 0, 0, time.perf_counter()
    while True:
        env.step(acts[i % len(acts)])
        i += 1
        steps += n
        if i % 16 == 0 and time.perf_counter() - t0 >= seconds:
            return steps / (time.perf_counter() - t0)


def rust_rate(task: str, seconds: float) -> float:
    line = _mctspo.bench_env(task, seconds)[0]
    fields = dict(kv.split("=", 1) for kv in line.split())
    return float(fields["steps_per_s"])


def gymnasium_rate(gym_id: str, seconds: float) -> float | None:
    try:
        import gymnasium

        env = gymnasium.make(gym_id)
    except Exception:
        return None
    env.reset(seed=0)
    acts = _actions(1, env.action_space.shape[0])[:, 0].astype(np.float32)
    steps, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        for a in acts[:16]:
            _, _, te, tr, _ = env.step(a)
            steps += 1
            if te or tr:
                env.reset()
    return steps / (time.perf_counter() - t0)


def envpool_rate(gym_id: str, n: int, threads: int, seconds: float) -> float | None:
    try:
        import envpool

        env = envpool.make_gymnasium(gym_id, num_envs=n, num_threads=threads)
    except Exception:
        return None
    env.reset()
    acts = _actions(n, env.action_space.shape[0])
    steps, i, t0 = 0, 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        env.step(acts[i % len(acts)])
        i += 1
        steps += n
    return steps / (time.perf_counter() - t0)


def main(argv=None) -> None:
    p = argparse.ArgumentParser(prog="python -m mctspo.bench", description=__doc__)
    p.add_argument("--tasks", default=",".join(TASKS), help="comma-separated task names")
    p.add_argument("--seconds", type=float, default=1.0, help="seconds per measurement")
    p.add_argument("--sizes", default="1,16,64", help="numbers of sub-envs")
    p.add_argument("--threads", default="1,2", help="thread counts")
    a = p.parse_args(argv)
    sizes = [int(s) for s in a.sizes.split(",")]
    threads = [int(t) for t in a.threads.split(",")]
    for task in a.tasks.split(","):
        rust = rust_rate(task, a.seconds)
        print(f"bench=rust-task-layer env={task} threads=1 steps_per_s={rust:.0f}", flush=True)
        for t in threads:
            for n in sizes:
                r = vector_rate(task, n, t, a.seconds)
                print(
                    f"bench=mctspo-vector env={task} num_envs={n} threads={t} steps_per_s={r:.0f} "
                    f"per_thread_over_rust={r / t / rust:.3f}",
                    flush=True,
                )
        gym_id = GYMNASIUM.get(task)
        if gym_id:
            g = gymnasium_rate(gym_id, a.seconds)
            print(f"bench=gymnasium env={gym_id} num_envs=1 steps_per_s={'not-installed' if g is None else f'{g:.0f}'}", flush=True)
            for t in threads:
                e = envpool_rate(gym_id, 64, t, a.seconds)
                print(f"bench=envpool env={gym_id} num_envs=64 threads={t} steps_per_s={'not-installed' if e is None else f'{e:.0f}'}", flush=True)


if __name__ == "__main__":
    main()
