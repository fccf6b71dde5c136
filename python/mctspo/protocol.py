"""The paper's protocol for a method written in Python: a trial hands out an env whose
every episode is charged and recorded by the harness's own recorder, so the run lands in
`mctspo table`, `compare`, `plot` and `export` beside the published ones."""

from __future__ import annotations

import json
from typing import Any

import gymnasium

from . import _mctspo
from ._mctspo import BudgetExhausted
from .envs import as_action, spaces_of, step_info, task_params
from .vector import MctspoVectorEnv


def _budget_text(budget: Any) -> str:
    if isinstance(budget, float) and budget.is_integer():
        return repr(int(budget))
    return str(budget)


class _TrialCounts:
    """What both trial envs say of their trial's charges."""

    _core: Any

    @property
    def env_steps(self) -> int:
        """Charged env steps so far."""
        return self._core.env_steps

    @property
    def budget(self) -> int:
        return self._core.budget

    @property
    def remaining(self) -> int:
        return max(0, self._core.budget - self._core.env_steps)

    @property
    def best_return(self) -> float:
        return self._core.best_return

    @property
    def exhausted(self) -> bool:
        return self._core.exhausted


class TrialEnv(_TrialCounts, gymnasium.Env):
    """The trial's env. `reset` refuses a new episode once the budget is spent
    (`mctspo.BudgetExhausted`); the episode in progress may finish, as in the harness.
    A reset before an episode ended charges its steps but gives it no return."""

    metadata = {"render_modes": []}

    def __init__(self, core, info):
        self._core = core
        self.info = info
        self.observation_space, self.action_space = spaces_of(info)
        self.render_mode = None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        return self._core.reset(), {}

    def step(self, action):
        obs, reward, terminated, truncated, goal, cut = self._core.step(as_action(action, self.info.act_dim))
        return obs, reward, terminated, truncated, step_info(goal, cut)

class TrialVectorEnv(_TrialCounts, MctspoVectorEnv):
    """The vector env of a trial with `num_envs`: N sub-envs with next-step autoreset, as
    `mctspo.vector`'s, whose every finished sub-episode is an episode of the record, in
    sub-env order within a step. At the budget the sub-episodes still in flight are
    charged as abandoned and a further step or reset raises `mctspo.BudgetExhausted`;
    `reset` abandons (charges) those in flight. The autoreset step is not charged."""

    def __init__(self, core, info, num_envs: int, copy: bool = True):
        self.task = info.name
        self.num_envs = int(num_envs)
        self.render_mode = None
        self._core = core
        self._buffers(info, copy)

    def get_state(self, index: int) -> bytes:
        raise NotImplementedError("a trial's sub-envs cannot be saved: a restore would rerun charged steps")

    def set_state(self, index: int, state) -> None:
        raise NotImplementedError("a trial's sub-envs cannot be restored: a restore would rerun charged steps")

    def close_extras(self, **kwargs) -> None:
        """The trial ends with its `with` block (or finish/fail), not here."""


class Trial:
    """One trial of a method under the protocol, as a context manager handing out its
    env:

        with mctspo.Trial(env="hopper", budget=2e7, count="nominal", trial=0,
                          algo="my-method", config="lr1e-3", out="results/mine") as env:
            while True:
                obs, _ = env.reset()     # raises BudgetExhausted once the budget is spent
                ...

    `count="nominal"` charges every episode one horizon however early it ended (how
    MCTSPO and Deep GA are charged in the paper), `"real"` the steps that ran. The
    record is `<out>/<env>/<algo>-<config>/trial-<k>.json` with its curve beside it:
    `complete` once the budget is spent, `failed` with the exception's message if the
    block raises (BudgetExhausted ends the block cleanly), and `failed` too when the
    block ends before the budget is spent (then RuntimeError). `settings` is stored as
    the record's `config`; task parameters are keyword arguments (`target_x=2.5`)."""

    def __init__(
        self,
        env: str,
        budget: Any,
        algo: str,
        out: str,
        trial: int = 0,
        config: str = "default",
        count: str = "nominal",
        seed: int | None = None,
        settings: dict | None = None,
        model: str | None = None,
        overwrite: bool = False,
        num_envs: int | None = None,
        num_threads: int = 1,
        **params: Any,
    ):
        pairs = task_params(env, params)
        info = _mctspo.task_info(env, pairs, model)
        settings_json = json.dumps(settings or {}, allow_nan=False)
        args = (
            env, pairs, model, _budget_text(budget), count, int(trial),
            int(trial if seed is None else seed), algo, config, settings_json, str(out), overwrite,
        )
        self.env: TrialEnv | TrialVectorEnv
        if num_envs is None:
            self._core = _mctspo.TrialCore(*args)
            self.env = TrialEnv(self._core, info)
        else:
            self._core = _mctspo.VectorTrialCore(*args, int(num_envs), int(num_threads))
            self.env = TrialVectorEnv(self._core, info, int(num_envs))
        self.record_path: str | None = None

    @property
    def record(self) -> dict | None:
        """The record as written, once the trial has ended."""
        if self.record_path is None:
            return None
        with open(self.record_path) as f:
            return json.load(f)

    def __enter__(self) -> TrialEnv | TrialVectorEnv:
        return self.env

    def __exit__(self, exc_type, exc, tb) -> bool:
        if exc_type is None or issubclass(exc_type, BudgetExhausted):
            path = self._core.json_path
            try:
                self.record_path = self._core.finish()
            except RuntimeError:
                self.record_path = path
                raise
            return exc_type is not None
        self.record_path = self._core.json_path
        message = f"{exc_type.__name__}: {exc}"
        self._core.fail(message)
        return False

    def finish(self) -> str:
        """Ends the trial outside a `with` block; the record's path."""
        self.record_path = self._core.finish()
        return self.record_path

    def fail(self, message: str) -> None:
        self.record_path = self._core.json_path
        self._core.fail(message)
