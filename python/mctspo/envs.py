"""One task as a gymnasium environment."""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from . import _mctspo

# gymnasium id -> the harness's task name.
GYM_IDS = {
    "mctspo/Acrobot-v0": "acrobot",
    "mctspo/MountainCar-v0": "mountain-car",
    "mctspo/BipedalWalker-v0": "bipedal-walker",
    "mctspo/Hopper-v0": "hopper",
    "mctspo/HalfCheetah-v0": "half-cheetah",
    "mctspo/Ant-v0": "ant",
    "mctspo/HopperGym-v0": "hopper-gym",
    "mctspo/HalfCheetahGym-v0": "half-cheetah-gym",
    "mctspo/AntGym-v0": "ant-gym",
}

_NO_RENDER = (
    "render_mode={!r}: mctspo's tasks have no renderer (there is no GL context on the "
    "machines it runs on); use render_mode=None"
)


def tasks() -> list[str]:
    """The harness's task names, in `mctspo envs` order."""
    return [name for name, _ in _mctspo.task_names()]


def task_params(
    task: str, params: dict[str, Any], max_episode_steps: int | None = None
) -> list[tuple[str, float]]:
    """The keyword arguments of a task as the harness's `KEY=VALUE` pairs; the
    horizon may come as gymnasium's `max_episode_steps`."""
    pairs = []
    for key, value in params.items():
        if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
            raise ValueError(f"parameter {key}={value!r} of env `{task}`: expected a number")
        pairs.append((key, float(value)))
    if max_episode_steps is not None:
        horizon = params.get("horizon")
        if horizon is not None and float(horizon) != float(max_episode_steps):
            raise ValueError(
                f"horizon={horizon} and max_episode_steps={max_episode_steps} differ: "
                "they are the same thing here, give one"
            )
        if horizon is None:
            pairs.append(("horizon", float(max_episode_steps)))
    return pairs


def spaces_of(info) -> tuple[spaces.Box, spaces.Box]:
    obs = spaces.Box(
        low=np.asarray(info.obs_low, dtype=np.float64),
        high=np.asarray(info.obs_high, dtype=np.float64),
        dtype=np.float64,
    )
    act = spaces.Box(low=-info.act_bound, high=info.act_bound, shape=(info.act_dim,), dtype=np.float64)
    return obs, act


def as_action(action: Any, act_dim: int) -> np.ndarray:
    a = np.ascontiguousarray(action, dtype=np.float64)
    if a.shape != (act_dim,):
        raise ValueError(f"the action has shape {a.shape}, expected ({act_dim},) (the task's action dimension)")
    return a


def step_info(goal: bool, cut: str | None) -> dict[str, Any]:
    info: dict[str, Any] = {"goal": goal}
    if cut is not None:
        info["cut"] = cut
    return info


class MctspoEnv(gymnasium.Env):
    """One of the harness's tasks. `terminated` is the task's own end (goal or fall, or
    an episode the physics engine cut, with `info["cut"]`); `truncated` is the horizon.
    The paper's tasks start from one fixed state: `reset(seed=...)` seeds
    `self.np_random` as gymnasium asks, and the start does not depend on it."""

    metadata = {"render_modes": []}

    def __init__(
        self,
        task: str,
        render_mode: str | None = None,
        model: str | None = None,
        max_episode_steps: int | None = None,
        **params: Any,
    ):
        if render_mode is not None:
            raise ValueError(_NO_RENDER.format(render_mode))
        pairs = task_params(task, params, max_episode_steps)
        self.task = task
        self.render_mode = None
        self._core = _mctspo.Env(task, pairs, model)
        self.info = _mctspo.task_info(task, pairs, model)
        self.observation_space, self.action_space = spaces_of(self.info)
        self._act_dim = self.info.act_dim

    @property
    def horizon(self) -> int:
        return self.info.horizon

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        return self._core.reset(), {}

    def step(self, action):
        obs, reward, terminated, truncated, goal, cut = self._core.step(as_action(action, self._act_dim))
        return obs, reward, terminated, truncated, step_info(goal, cut)

    def render(self):
        raise NotImplementedError(_NO_RENDER.format(self.render_mode))


def make(name: str, **params: Any) -> MctspoEnv:
    """The task `name` as the CLI names it (`hopper`, `mountain-car`), with its
    parameters as keyword arguments (`target_x=2.5`, `power=0.002`, `horizon=200`) and
    `model="body.xml"`; checked with the CLI's ranges and messages (ValueError)."""
    return MctspoEnv(name, **params)
