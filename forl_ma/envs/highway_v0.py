"""highway-env's ``highway-fast-v0`` as a one-agent PettingZoo parallel env.

Agent ``"agent_0"``. ``continuous=True`` (the paper's main setting, appendix A.3) uses
``ContinuousAction``: ``Box(2,)`` = (acceleration, steering), normalised to [-1, 1].
``continuous=False`` uses ``DiscreteMetaAction``: ``Discrete(5)`` = (lane left, idle, lane right,
faster, slower). The Kinematics observation (5 vehicles × 5 features) is flattened to
``Box(25,)``. About 22 env steps/s on one core of this machine kind (its IDM/MOBIL neighbour
search dominates): budget training accordingly.
"""

from __future__ import annotations

import gymnasium
import highway_env  # noqa: F401 - registers the highway envs
from gymnasium.wrappers import FlattenObservation
from pettingzoo.utils import parallel_to_aec

from forl_ma.envs.gym_adapter import GymParallelEnv

NAME = "highway_v0"


class raw_env(GymParallelEnv):  # noqa: N801 - PettingZoo naming convention
    """highway-fast-v0 with one agent; ``config`` entries override highway-env's config."""

    metadata = {"name": NAME, "render_modes": ["rgb_array", "human"], "is_parallelizable": True}

    def __init__(self, continuous: bool = True, render_mode: str | None = None, config: dict | None = None):
        action = {"type": "ContinuousAction"} if continuous else {"type": "DiscreteMetaAction"}
        full_config = {"action": action, **(config or {})}
        gym_env = gymnasium.make("highway-fast-v0", render_mode=render_mode, config=full_config)
        super().__init__(FlattenObservation(gym_env), NAME)
        self.continuous = continuous


def parallel_env(continuous: bool = True, render_mode: str | None = None, config: dict | None = None) -> raw_env:
    return raw_env(continuous=continuous, render_mode=render_mode, config=config)


def env(continuous: bool = True, render_mode: str | None = None, config: dict | None = None):
    """AEC version (PettingZoo convention)."""
    return parallel_to_aec(parallel_env(continuous=continuous, render_mode=render_mode, config=config))
