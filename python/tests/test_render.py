"""Frames: render_mode="rgb_array" on all nine ids (check_env's render check, frames that
follow the body, the same episode with and without rendering), gymnasium's RecordVideo
around them, the vector env's frames, "human" refused, and a published policy's video."""

import subprocess
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.wrappers import RecordVideo

import mctspo

from conftest import REPO

IDS = list(mctspo.GYM_IDS)
HOPPER_RECORD = REPO / "results/table1/hopper/mctspo-k0.3_a0.3_c10/trial-0.json"


@pytest.mark.parametrize("gym_id", IDS)
def test_check_env_passes_with_rgb_array_frames_that_follow_the_body(gym_id):
    env = gym.make(gym_id, render_mode="rgb_array", width=96, height=64)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", message=".*observation space (minimum|maximum) value is")
        check_env(env.unwrapped)
    assert env.metadata["render_fps"] > 0
    env.reset(seed=0)
    first = env.render()
    assert first.shape == (64, 96, 3) and first.dtype == np.uint8
    rng = np.random.default_rng(1)
    for _ in range(20):
        _, _, terminated, truncated, _ = env.step(rng.uniform(-1, 1, env.action_space.shape))
        if terminated or truncated:
            break
    later = env.render()
    # MountainCar's car moves least: a few pixels of a 96 x 64 frame.
    assert (later != first).any(axis=2).sum() > 3
    env.reset(seed=0)
    np.testing.assert_array_equal(env.render(), first)


@pytest.mark.parametrize("task", ["acrobot", "bipedal-walker", "ant"])
def test_an_episode_is_the_same_bits_with_and_without_rendering(task):
    plain, drawn = mctspo.make(task), mctspo.make(task, render_mode="rgb_array", width=48, height=48)
    actions = np.random.default_rng(5).uniform(-1, 1, (60,) + plain.action_space.shape)
    o1, _ = plain.reset(seed=0)
    o2, _ = drawn.reset(seed=0)
    for a in actions:
        drawn.render()
        s1, s2 = plain.step(a), drawn.step(a)
        np.testing.assert_array_equal(s1[0], s2[0])
        assert s1[1:4] == s2[1:4]
        if s1[2] or s1[3]:
            break


@pytest.mark.parametrize("gym_id", IDS)
def test_record_video_writes_a_playable_file(tmp_path, gym_id):
    env = RecordVideo(
        gym.make(gym_id, render_mode="rgb_array", width=128, height=96, max_episode_steps=40),
        str(tmp_path / "videos"),
        episode_trigger=lambda e: True,
        disable_logger=True,
    )
    env.reset(seed=0)
    steps = 0
    while True:
        steps += 1
        _, _, terminated, truncated, _ = env.step(np.zeros(env.action_space.shape))
        if terminated or truncated:
            break
    env.close()
    (video,) = (tmp_path / "videos").glob("*.mp4")
    probe = subprocess.run(
        ["ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0",
         "-show_entries", "stream=nb_read_frames,width,height", "-of", "csv=p=0", str(video)],
        capture_output=True, text=True, check=True,
    )
    width, height, frames = probe.stdout.strip().split(",")
    # RecordVideo draws the reset and every step; moviepy, writing at the robots'
    # fractional rate (60.6 frames/s), may drop the last in rounding the duration.
    assert (int(width), int(height)) == (128, 96)
    assert int(frames) in (steps, steps + 1)


def test_the_vector_env_renders_one_frame_per_sub_env():
    venv = mctspo.vector.make("mountain-car", num_envs=3, render_mode="rgb_array", width=60, height=40)
    venv.reset(seed=0)
    venv.step(np.array([[1.0], [-1.0], [0.0]]))
    for _ in range(5):
        venv.step(np.array([[1.0], [-1.0], [0.0]]))
    frames = venv.render()
    assert len(frames) == 3 and all(f.shape == (40, 60, 3) for f in frames)
    assert not np.array_equal(frames[0], frames[1])
    lone = mctspo.make("mountain-car", render_mode="rgb_array", width=60, height=40)
    lone.reset(seed=0)
    for _ in range(6):
        lone.step(np.array([1.0]))
    np.testing.assert_array_equal(lone.render(), frames[0])


def test_render_modes_other_than_rgb_array_are_refused_clearly(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(ValueError, match="needs a display"):
        mctspo.make("hopper", render_mode="human")
    with pytest.raises(ValueError, match="expected None or one of"):
        mctspo.make("hopper", render_mode="ansi")
    with pytest.raises(ValueError, match="frame size"):
        mctspo.make("hopper", render_mode="rgb_array", width=0)
    with pytest.raises(ValueError, match="rgb_array"):
        mctspo.make("hopper", width=64)
    assert mctspo.make("acrobot").render() is None


def test_a_published_policy_writes_its_video(tmp_path, mctspo_bin):
    policy = mctspo.load_policy(HOPPER_RECORD)
    frames = policy.video(tmp_path / "walk.gif", width=80, height=60, frame_skip=4)
    cli = subprocess.run(
        [str(mctspo_bin), "video", str(HOPPER_RECORD), "--out", str(tmp_path / "cli.gif"),
         "--width", "80", "--height", "60", "--frame-skip", "4", "--quiet"],
        capture_output=True, text=True, check=True,
    )
    assert f"frames={frames} " in cli.stdout
    assert (tmp_path / "walk.gif").read_bytes() == (tmp_path / "cli.gif").read_bytes()
