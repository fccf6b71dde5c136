"""The vector env: each sub-env steps as a lone env given the same actions, with
gymnasium 1.x's next-step autoreset, on any number of threads."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import mctspo


@pytest.mark.parametrize("task,threads", [("acrobot", 1), ("mountain-car", 2), ("hopper", 2), ("bipedal-walker", 3)])
def test_sub_env_i_steps_as_a_single_env(task, threads):
    n = 5
    venv = mctspo.vector.make(task, num_envs=n, num_threads=threads, horizon=30)
    assert venv.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    singles = [mctspo.make(task, horizon=30) for _ in range(n)]
    obs, _ = venv.reset(seed=0)
    for i, e in enumerate(singles):
        assert np.array_equal(obs[i], e.reset()[0])
    rng = np.random.default_rng(1)
    ended = [False] * n
    for step in range(70):
        actions = rng.uniform(-1, 1, size=(n, venv.info.act_dim))
        obs, rewards, terminated, truncated, info = venv.step(actions)
        for i, e in enumerate(singles):
            if ended[i]:
                o, _ = e.reset()
                assert (rewards[i], terminated[i], truncated[i]) == (0.0, False, False)
                ended[i] = False
            else:
                o, r, te, tr, inf = e.step(actions[i])
                assert (rewards[i], terminated[i], truncated[i], info["goal"][i]) == (r, te, tr, inf["goal"])
                ended[i] = te or tr
            assert np.array_equal(obs[i], o), f"sub-env {i} step {step}"


def test_make_vec_uses_the_rust_vector_env():
    venv = gym.make_vec("mctspo/Acrobot-v0", num_envs=4, vectorization_mode="vector_entry_point")
    assert isinstance(venv, mctspo.vector.MctspoVectorEnv)
    assert venv.observation_space.shape == (4, 6)
    obs, _ = venv.reset()
    assert venv.observation_space.contains(obs)
    obs, *_ = venv.step(venv.action_space.sample())
    assert obs.shape == (4, 6)


def test_bad_shapes_and_counts_are_refused():
    with pytest.raises(ValueError, match="num_envs must be at least 1"):
        mctspo.vector.make("acrobot", num_envs=0)
    with pytest.raises(ValueError, match="num_threads"):
        mctspo.vector.make("acrobot", num_envs=2, num_threads=0)
    venv = mctspo.vector.make("acrobot", num_envs=2)
    venv.reset()
    with pytest.raises(ValueError, match=r"expected \(2, 1\)"):
        venv.step(np.zeros((3, 1)))


def test_copy_false_returns_the_buffers():
    venv = mctspo.vector.make("mountain-car", num_envs=3, copy=False)
    a, _ = venv.reset()
    b, *_ = venv.step(np.zeros((3, 1)))
    assert a is b
