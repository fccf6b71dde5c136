"""The nine tasks as gymnasium environments: registration, spaces, the step contract,
check_env, and the errors a user meets."""

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import mctspo

TASKS = list(mctspo.GYM_IDS.values())


def test_every_task_is_registered_under_its_id():
    assert set(mctspo.tasks()) == set(TASKS)
    for gym_id, task in mctspo.GYM_IDS.items():
        env = gym.make(gym_id)
        assert env.unwrapped.task == task
        assert env.spec.max_episode_steps == env.unwrapped.horizon


@pytest.mark.parametrize("task", TASKS)
def test_check_env_passes_without_warnings(task):
    env = mctspo.make(task)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        if task == "bipedal-walker":
            # gym's walker states no observation bound (nothing clamps its speeds), so
            # its space is unbounded, which check_env only advises against.
            warnings.filterwarnings("ignore", message=".*observation space (minimum|maximum) value is")
        check_env(env, skip_render_check=True)
    assert env.observation_space.dtype == np.float64
    assert env.action_space.dtype == np.float32
    assert np.all(env.action_space.low == -1.0) and np.all(env.action_space.high == 1.0)


@pytest.mark.parametrize("task", ["acrobot", "mountain-car", "hopper"])
def test_observations_stay_in_the_space_under_random_actions(task):
    env = mctspo.make(task)
    env.action_space.seed(3)
    obs, _ = env.reset(seed=3)
    for _ in range(300):
        assert env.observation_space.contains(obs), obs
        obs, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            obs, _ = env.reset()


def test_the_start_is_fixed_whatever_the_seed():
    env = mctspo.make("hopper")
    a, _ = env.reset(seed=1)
    b, _ = env.reset(seed=2)
    assert np.array_equal(a, b)


def test_truncated_at_the_horizon_and_terminated_at_the_goal():
    env = mctspo.make("mountain-car", horizon=5)
    env.reset()
    flags = [env.step(np.zeros(1))[2:4] for _ in range(5)]
    assert flags == [(False, False)] * 4 + [(False, True)]
    with pytest.raises(mctspo.ResetNeeded, match="reset"):
        env.step(np.zeros(1))
    # Acrobot with a tip height it starts at ends on its first step, on the goal.
    env = mctspo.make("acrobot", y_goal=-2)
    env.reset()
    _, reward, terminated, truncated, info = env.step(np.zeros(1))
    assert (terminated, truncated, info["goal"]) == (True, False, True)
    assert reward == 1.0


def test_a_nan_action_ends_the_episode_as_a_fall():
    env = mctspo.make("hopper")
    env.reset()
    _, reward, terminated, truncated, info = env.step(np.array([0.0, np.nan, 0.0]))
    assert terminated and not truncated and info["cut"] == "diverged" and not info["goal"]
    assert reward == -1.0 or reward <= 0.0


def test_bad_input_raises_the_clis_messages():
    with pytest.raises(ValueError, match=r"parameter target_x=10000 of env `hopper` is out of range"):
        mctspo.make("hopper", target_x=1e4)
    with pytest.raises(ValueError, match="has no parameter `powr`"):
        mctspo.make("mountain-car", powr=0.002)
    with pytest.raises(ValueError, match="unknown env `hoper`"):
        mctspo.make("hoper")
    with pytest.raises(ValueError, match="only for MuJoCo tasks"):
        mctspo.make("acrobot", model="x.xml")
    with pytest.raises(ValueError, match="expected None or one of"):
        gym.make("mctspo/Hopper-v0", render_mode="rgb")
    env = mctspo.make("hopper")
    with pytest.raises(mctspo.ResetNeeded, match="before reset"):
        env.step(np.zeros(3))
    env.reset()
    with pytest.raises(ValueError, match=r"shape \(2,\), expected \(3,\)"):
        env.step(np.zeros(2))


def test_parameters_reach_the_task():
    env = mctspo.make("hopper", target_x=2.5)
    assert dict(env.info.params)["target_x"] == 2.5
    assert env.info.label == "hopper@target_x=2.5"
    env = gym.make("mctspo/MountainCar-v0", power=0.002)
    assert dict(env.unwrapped.info.params)["power"] == 0.002
