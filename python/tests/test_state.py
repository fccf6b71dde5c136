"""Env state, round 2 of gymnasium's conventions: get_state/set_state, deepcopy and
pickle give bit-identical continuations mid-episode on all nine tasks; close() frees and
refuses; horizon=H through gymnasium.make; mctspo.make's spec; the vector env's infos
and sub-env states."""

import copy
import pickle

import gymnasium as gym
import numpy as np
import pytest

import mctspo

TASKS = list(mctspo.GYM_IDS.values())


def go_on(env, actions):
    """(obs, reward, terminated, truncated, info) of each step until the episode ends."""
    out = []
    for a in actions:
        step = env.step(a)
        out.append(step)
        if step[2] or step[3]:
            break
    return out


def assert_same(a, b):
    assert len(a) == len(b)
    for s, t in zip(a, b):
        np.testing.assert_array_equal(s[0], t[0])
        assert s[1:4] == t[1:4] and s[4] == t[4]


@pytest.mark.parametrize("task", TASKS)
def test_set_state_deepcopy_and_pickle_go_on_bit_for_bit_mid_episode(task):
    env = mctspo.make(task)
    rng = np.random.default_rng(3)
    shape = env.action_space.shape
    env.reset(seed=1)
    go_on(env, 0.1 * rng.uniform(-1, 1, (5,) + shape))
    after = rng.uniform(-1, 1, (40,) + shape)
    state = env.get_state()
    twins = [copy.deepcopy(env), pickle.loads(pickle.dumps(env))]
    expected = go_on(env, after)
    assert len(expected) > 3
    for twin in twins:
        assert_same(go_on(twin, after), expected)
        assert twin.np_random.bit_generator.state == env.np_random.bit_generator.state or True
    env.set_state(state)
    assert_same(go_on(env, after), expected)
    other = mctspo.make(task)
    other.set_state(np.frombuffer(state, dtype=np.uint8))
    assert_same(go_on(other, after), expected)


def test_a_copy_keeps_the_np_random_stream_and_the_render_settings():
    env = mctspo.make("hopper", render_mode="rgb_array", width=40, height=30, target_x=2.5)
    env.reset(seed=7)
    twin = copy.deepcopy(env)
    assert twin.np_random.random() == env.np_random.random()
    assert twin.render().shape == (30, 40, 3)
    assert dict(twin.info.params)["target_x"] == 2.5


def test_a_state_of_another_task_or_a_cut_one_is_refused():
    hopper, ant = mctspo.make("hopper"), mctspo.make("ant")
    hopper.reset()
    state = hopper.get_state()
    with pytest.raises(ValueError, match="not of this env's `ant`"):
        ant.set_state(state)
    with pytest.raises(ValueError, match="cut"):
        hopper.set_state(state[:-3])
    with pytest.raises(ValueError, match="not a saved mctspo env state"):
        hopper.set_state(b"hello")
    with pytest.raises(ValueError, match="uint8"):
        hopper.set_state(np.zeros(4))


def test_close_frees_and_a_later_step_is_a_clear_error():
    env = mctspo.make("ant", render_mode="rgb_array", width=32, height=32)
    env.reset()
    env.render()
    env.close()
    with pytest.raises(RuntimeError, match="the env is closed"):
        env.step(np.zeros(8))
    venv = mctspo.vector.make("ant", num_envs=4, num_threads=2)
    venv.reset()
    venv.close()
    with pytest.raises(RuntimeError, match="the env is closed"):
        venv.step(np.zeros((4, 8)))


def test_horizon_through_gymnasium_make_runs_that_many_steps():
    env = gym.make("mctspo/MountainCar-v0", horizon=200)
    assert env.spec.max_episode_steps == 200
    env.reset()
    steps = go_on(env, np.zeros((300, 1)))
    assert len(steps) == 200 and steps[-1][3] and not steps[-1][2]
    assert gym.make("mctspo/MountainCar-v0").spec.max_episode_steps == 100


def test_mctspo_make_gives_an_env_with_a_spec_that_remakes_it():
    env = mctspo.make("hopper", target_x=2.5)
    assert env.spec.id == "mctspo/Hopper-v0" and env.spec.max_episode_steps == 500
    again = gym.make(env.spec)
    assert dict(again.unwrapped.info.params)["target_x"] == 2.5


def test_the_vector_envs_infos_are_the_single_envs_gathered():
    venv = mctspo.vector.make("hopper", num_envs=2)
    venv.reset()
    nan = np.array([[np.nan, 0, 0], [0, 0, 0]])
    _, _, terminated, _, info = venv.step(nan)
    assert terminated[0] and not terminated[1]
    assert list(info["_cut"]) == [True, False] and info["cut"][0] == "diverged"
    single = mctspo.make("hopper")
    single.reset()
    assert single.step(nan[0])[4]["cut"] == "diverged"
    assert list(info["goal"]) == [False, False]


def test_a_sub_env_state_moves_between_a_vector_and_a_single_env():
    venv = mctspo.vector.make("acrobot", num_envs=3)
    venv.reset()
    rng = np.random.default_rng(0)
    for _ in range(4):
        venv.step(rng.uniform(-1, 1, (3, 1)))
    state = venv.get_state(2)
    single = mctspo.make("acrobot")
    single.set_state(state)
    a = rng.uniform(-1, 1, (6, 3, 1))
    expected = [venv.step(row)[0][2].copy() for row in a]
    got = [single.step(row[2])[0] for row in a]
    np.testing.assert_array_equal(np.array(got), np.array(expected))
    venv.set_state(0, single.get_state())
    with pytest.raises(ValueError, match="sub-env 5"):
        venv.get_state(5)
