"""The MCTSPO paper's six tasks as gymnasium environments, and its protocol, from the
mctspo benchmark harness. Every task, reward and step count is the harness's own (the
Rust library underneath); this package converts and calls it.

    import gymnasium as gym
    import mctspo                      # registers mctspo/Hopper-v0 and the others
    env = gym.make("mctspo/Hopper-v0")
    env = mctspo.make("hopper", target_x=2.5)   # the CLI's task names and parameters
"""

from . import _mctspo
from ._mctspo import BudgetExhausted, ResetNeeded
from .envs import GYM_IDS, MctspoEnv, make, tasks
from .policy import load_policy, video
from .protocol import Trial
from .run import run
from . import vector

__all__ = [
    "BudgetExhausted",
    "ResetNeeded",
    "GYM_IDS",
    "MctspoEnv",
    "Trial",
    "load_policy",
    "make",
    "run",
    "tasks",
    "vector",
    "video",
]


def _register() -> None:
    import gymnasium

    for gym_id, task in GYM_IDS.items():
        if gym_id in gymnasium.registry:
            continue
        gymnasium.register(
            id=gym_id,
            entry_point="mctspo.envs:MctspoEnv",
            vector_entry_point="mctspo.vector:make_vec_entry_point",
            # No TimeLimit: the env ends episodes at its own horizon (`horizon=H` works
            # through gymnasium.make), and its spec states it.
            max_episode_steps=None,
            kwargs={"task": task},
        )


_register()
