"""One task as a gymnasium environment."""

from __future__ import annotations

import dataclasses
import os
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.envs.registration import EnvSpec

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

RENDER_MODES = ["rgb_array"]


def check_render_mode(render_mode: str | None) -> None:
    """Refuses a render mode the tasks do not draw, with what to do instead."""
    if render_mode is None or render_mode in RENDER_MODES:
        return
    if render_mode == "human":
        if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
            raise ValueError(
                'render_mode="human" needs a display, and this machine has none (DISPLAY '
                'and WAYLAND_DISPLAY are unset): use render_mode="rgb_array", with '
                "gymnasium.wrappers.RecordVideo to write the frames to a file"
            )
        raise ValueError(
            'render_mode="human": mctspo draws rgb_array frames; for a window use '
            'render_mode="rgb_array" inside gymnasium.wrappers.HumanRendering'
        )
    raise ValueError(f"render_mode={render_mode!r}: expected None or one of {RENDER_MODES}")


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
    # float32, as gymnasium's own MuJoCo envs and stable-baselines3 ask: the harness's
    # policies emit f32 actions, so the space loses nothing of theirs; an action is widened
    # to f64 as given (a float64 action is not rounded), as `mctspo rollout` reads it.
    act = spaces.Box(low=-info.act_bound, high=info.act_bound, shape=(info.act_dim,), dtype=np.float32)
    return obs, act


def gym_id(task: str) -> str:
    """The gymnasium id registered for a task name."""
    return next(i for i, t in GYM_IDS.items() if t == task)


def as_state(state: Any) -> bytes:
    """A saved state given as bytes, bytearray, memoryview or a uint8 numpy array."""
    if isinstance(state, np.ndarray):
        if state.dtype != np.uint8:
            raise ValueError(f"a saved state as a numpy array must be uint8, got {state.dtype}")
        return state.tobytes()
    return bytes(memoryview(state))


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

    # render_fps is the task's control rate, set per instance (the robots' follows their
    # model's timestep); the class states the modes, which gymnasium.make reads.
    metadata = {"render_modes": RENDER_MODES, "render_fps": 30}

    def __init__(
        self,
        task: str,
        render_mode: str | None = None,
        model: str | None = None,
        max_episode_steps: int | None = None,
        width: int | None = None,
        height: int | None = None,
        camera: str | None = None,
        **params: Any,
    ):
        """`width`, `height` (pixels) and `camera` (the robots': "track", "overview" or a
        camera the MJCF names) shape the frames of `render_mode="rgb_array"`."""
        check_render_mode(render_mode)
        pairs = task_params(task, params, max_episode_steps)
        # What pickling and deepcopy rebuild the env from (its state goes beside).
        self._args = dict(
            task=task, render_mode=render_mode, model=model, width=width, height=height,
            camera=camera, **dict(pairs),
        )
        self.task = task
        self.render_mode = render_mode
        self._core = _mctspo.Env(task, pairs, model)
        self.info = _mctspo.task_info(task, pairs, model)
        self.observation_space, self.action_space = spaces_of(self.info)
        self._act_dim = self.info.act_dim
        self.metadata = {"render_modes": RENDER_MODES, "render_fps": self._core.render_fps()}
        if render_mode == "rgb_array":
            self.width, self.height = self._core.enable_render(width, height, camera)
        elif (width, height, camera) != (None, None, None):
            raise ValueError('width, height and camera shape the frames of render_mode="rgb_array"')
        # `gymnasium.make` replaces this with its own spec (the setter below keeps the
        # horizon in it); `mctspo.make` keeps it.
        kwargs = {k: v for k, v in self._args.items() if v is not None}
        self.spec = EnvSpec(id=gym_id(task), entry_point="mctspo.envs:MctspoEnv", kwargs=kwargs)

    @property
    def spec(self) -> EnvSpec | None:
        return self._spec

    @spec.setter
    def spec(self, value: EnvSpec | None) -> None:
        # The env ends its episodes at its own horizon (`truncated`), so it is registered
        # without gymnasium's TimeLimit (which would cut `horizon=200` at the registered
        # 100); the spec still states the horizon, as a TimeLimit's would.
        if value is not None and value.max_episode_steps is None:
            value = dataclasses.replace(value, max_episode_steps=self.horizon)
        self._spec = value

    @property
    def horizon(self) -> int:
        return self.info.horizon

    def get_state(self) -> bytes:
        """The env's whole state as bytes (the task's own state, or for the walker the
        episode's actions, replayed on restore); `set_state` puts it back, into this env
        or another of the same task and parameters, and the episode goes on bit for bit."""
        return self._core.get_state()

    def set_state(self, state: Any) -> None:
        """Puts back a state of `get_state` (bytes-like or a uint8 numpy array)."""
        self._core.set_state(as_state(state))

    def __getstate__(self) -> dict[str, Any]:
        return {
            "args": self._args,
            "state": self.get_state(),
            "np_random": self._np_random,
            "np_random_seed": self._np_random_seed,
            "spec": self._spec,
        }

    def __setstate__(self, saved: dict[str, Any]) -> None:
        MctspoEnv.__init__(self, **saved["args"])
        self.set_state(saved["state"])
        self._np_random = saved["np_random"]
        self._np_random_seed = saved["np_random_seed"]
        self._spec = saved["spec"]

    def close(self) -> None:
        """Frees the task's engine state and renderer now; a later step raises."""
        core = getattr(self, "_core", None)  # None when __init__ refused its arguments
        if core is not None:
            core.close()
        super().close()

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        return self._core.reset(), {}

    def step(self, action):
        obs, reward, terminated, truncated, goal, cut = self._core.step(as_action(action, self._act_dim))
        return obs, reward, terminated, truncated, step_info(goal, cut)

    def render(self):
        """The current state as an (H, W, 3) uint8 frame (`render_mode="rgb_array"`), None
        when the env was made without a render mode, as gymnasium's envs return."""
        if self.render_mode is None:
            gymnasium.logger.warn(
                'render() of an env made with render_mode=None: make it with render_mode="rgb_array"'
            )
            return None
        return self._core.render()


def make(name: str, **params: Any) -> MctspoEnv:
    """The task `name` as the CLI names it (`hopper`, `mountain-car`), with its
    parameters as keyword arguments (`target_x=2.5`, `power=0.002`, `horizon=200`) and
    `model="body.xml"`; checked with the CLI's ranges and messages (ValueError)."""
    return MctspoEnv(name, **params)
