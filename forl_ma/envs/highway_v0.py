"""``highway_v0``: highway-env's ``highway-fast-v0`` as a one-agent PettingZoo env.

Agents
    ``["agent_0"]`` (the ego vehicle).
Action space
    ``continuous=True`` (the paper's main setting, appendix A.3): ``ContinuousAction``,
    ``Box(-1, 1, (2,))`` = (acceleration, steering), normalised. ``continuous=False``:
    ``DiscreteMetaAction``, ``Discrete(5)`` = (lane left, idle, lane right, faster, slower).
Observation space
    highway-env's Kinematics observation (5 vehicles × 5 features) flattened to ``Box(25,)``.
Reward
    highway-env's: high speed and the right lane rewarded, collisions penalised.
Episode end
    Termination on a collision (or leaving the road); truncation at highway-env's
    ``duration``.
Arguments
    ``continuous``, ``render_mode`` (None, ``"rgb_array"``, ``"human"``) and ``config``
    (entries override highway-env's config). About 22 env steps/s on one core here (its
    IDM/MOBIL neighbour search dominates): budget training accordingly.
Version history
    v0: initial release (highway-fast-v0).

>>> from forl_ma.envs import highway_v0
>>> env = highway_v0.parallel_env(continuous=True)
"""

from __future__ import annotations

import gymnasium
import highway_env  # noqa: F401 - registers the highway envs
from gymnasium.wrappers import FlattenObservation
from pettingzoo import AECEnv

from forl_ma.envs.gym_adapter import GymParallelEnv
from forl_ma.envs.pettingzoo_api import raw_aec, wrapped_aec

NAME = "highway_v0"
metadata = {"name": NAME, "render_modes": ["rgb_array", "human"], "is_parallelizable": True}


def parallel_env(continuous: bool = True, render_mode: str | None = None, config: dict | None = None) -> GymParallelEnv:
    """The parallel env (see the module docstring for the arguments)."""
    action = {"type": "ContinuousAction"} if continuous else {"type": "DiscreteMetaAction"}
    full_config = {"action": action, **(config or {})}
    gym_env = gymnasium.make("highway-fast-v0", render_mode=render_mode, config=full_config)
    env = GymParallelEnv(FlattenObservation(gym_env), NAME)
    return env


def raw_env(continuous: bool = True, render_mode: str | None = None, config: dict | None = None) -> AECEnv:
    """The AEC env: ``parallel_to_aec(parallel_env(...))``."""
    return raw_aec(parallel_env(continuous=continuous, render_mode=render_mode, config=config))


def env(continuous: bool = True, render_mode: str | None = None, config: dict | None = None) -> AECEnv:
    """The AEC env with PettingZoo's standard wrappers."""
    return wrapped_aec(parallel_env(continuous=continuous, render_mode=render_mode, config=config))
