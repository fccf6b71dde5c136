"""N copies of a task stepped on Rust threads, as a gymnasium vector env."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import _mctspo
from .envs import GYM_IDS, RENDER_MODES, check_render_mode, spaces_of, task_params


# The Rust vector's cut codes (0 none, 1 diverged, 2 warning) as the single env names them.
_CUT_NAMES = np.array([None, "diverged", "warning"], dtype=object)


class MctspoVectorEnv(VectorEnv):
    """`num_envs` sub-envs stepped on `num_threads` Rust threads with the GIL released,
    into preallocated arrays, with next-step autoreset: a sub-env whose episode ended
    is reset by its next `step` (that action is ignored; reward 0, neither flag).
    Sub-env i steps exactly as a lone env given the same actions. With `copy=False` the
    returned arrays are the env's own buffers, overwritten by the next step."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": RENDER_MODES}

    def __init__(
        self,
        task: str,
        num_envs: int,
        num_threads: int = 1,
        copy: bool = True,
        render_mode: str | None = None,
        model: str | None = None,
        max_episode_steps: int | None = None,
        width: int | None = None,
        height: int | None = None,
        camera: str | None = None,
        **params: Any,
    ):
        check_render_mode(render_mode)
        pairs = task_params(task, params, max_episode_steps)
        self.task = task
        self.num_envs = int(num_envs)
        self.render_mode = render_mode
        self._core = _mctspo.Vector(task, pairs, self.num_envs, int(num_threads), model)
        if render_mode == "rgb_array":
            self.width, self.height = self._core.enable_render(width, height, camera)
        elif (width, height, camera) != (None, None, None):
            raise ValueError('width, height and camera shape the frames of render_mode="rgb_array"')
        self._buffers(_mctspo.task_info(task, pairs, model), copy)

    def _buffers(self, info, copy: bool) -> None:
        """The spaces and the arrays every step writes into (`self.num_envs` set)."""
        self.info = info
        self.single_observation_space, self.single_action_space = spaces_of(self.info)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.copy = copy
        n, od = self.num_envs, self.info.obs_dim
        self._act_shape = (n, self.info.act_dim)
        self._obs = np.zeros((n, od), dtype=np.float64)
        self._rewards = np.zeros(n, dtype=np.float64)
        self._terminated = np.zeros(n, dtype=np.bool_)
        self._truncated = np.zeros(n, dtype=np.bool_)
        self._goal = np.zeros(n, dtype=np.bool_)
        self._cut = np.zeros(n, dtype=np.uint8)
        self._all = np.ones(n, dtype=np.bool_)

    def get_state(self, index: int) -> bytes:
        """Sub-env `index`'s whole state, as a single env's `get_state` gives it (a state
        of one may be set into the other)."""
        return self._core.get_state(int(index))

    def set_state(self, index: int, state) -> None:
        """Puts back a state into sub-env `index`; one saved at an episode's end is reset
        by that sub-env's next step, as one that ended there."""
        from .envs import as_state

        self._core.set_state(int(index), as_state(state))

    def close_extras(self, **kwargs) -> None:
        """Frees the sub-envs and their worker threads now; a later step raises."""
        core = getattr(self, "_core", None)  # None when __init__ refused its arguments
        if core is not None:
            core.close()

    def render(self) -> tuple[np.ndarray, ...] | None:
        """One (H, W, 3) uint8 frame per sub-env, in index order, as gymnasium's
        SyncVectorEnv gives them; None without a render mode."""
        if self.render_mode is None:
            return None
        return tuple(self._core.render(i) for i in range(self.num_envs))

    def reset(self, *, seed: int | list[int] | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self._core.reset_into(self._obs)
        return (self._obs.copy() if self.copy else self._obs), {}

    def step(self, actions, active=None):
        """gymnasium's step; `active` (N bools, an extension of gymnasium's contract)
        steps only the sub-envs it marks: the others are not stepped nor reset (their
        observation rows stay, reward 0, both flags false), so a population method can
        wait for its slowest episode without starting new ones."""
        a = np.ascontiguousarray(actions, dtype=np.float64)
        if a.shape != self._act_shape:
            raise ValueError(f"the actions have shape {a.shape}, expected {self._act_shape} (num_envs, action dimension)")
        mask = None if active is None else np.ascontiguousarray(active, dtype=np.bool_)
        if mask is not None and mask.shape != (self.num_envs,):
            raise ValueError(f"active has shape {mask.shape}, expected ({self.num_envs},)")
        self._core.step_into(
            a, self._obs, self._rewards, self._terminated, self._truncated, self._goal, self._cut, mask
        )
        # As gymnasium's SyncVectorEnv gathers the single env's infos: `goal` on every
        # step; `cut` ("diverged" or "warning") only where a sub-env was cut, `_cut` saying
        # where.
        cut = self._cut != 0
        info = {"goal": self._goal, "_goal": self._all, "cut": _CUT_NAMES[self._cut], "_cut": cut}
        if self.copy:
            info = {k: v.copy() for k, v in info.items()}
            return (
                self._obs.copy(),
                self._rewards.copy(),
                self._terminated.copy(),
                self._truncated.copy(),
                info,
            )
        return self._obs, self._rewards, self._terminated, self._truncated, info


def make(name: str, num_envs: int, num_threads: int = 1, **params: Any) -> MctspoVectorEnv:
    """`num_envs` copies of the task `name` (the CLI's names and parameters)."""
    return MctspoVectorEnv(name, num_envs=num_envs, num_threads=num_threads, **params)


def make_vec_entry_point(task: str, num_envs: int = 1, **kwargs: Any) -> MctspoVectorEnv:
    """What `gymnasium.make_vec(id, vectorization_mode="vector_entry_point")` calls."""
    return MctspoVectorEnv(task, num_envs=num_envs, **kwargs)


__all__ = ["MctspoVectorEnv", "make", "GYM_IDS"]
