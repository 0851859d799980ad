"""``lunarlander_v0``: Gymnasium's LunarLander-v3 (Box2D) as a one-agent PettingZoo env.

Agents
    ``["agent_0"]``.
Action space
    ``Discrete(4)``: noop, fire left engine, fire main engine, fire right engine
    (``continuous=True``: Gymnasium's ``Box(-1, 1, (2,))`` main/lateral throttle).
Observation space
    ``Box(8,)``: x, y, ẋ, ẏ, θ, θ̇, left leg contact, right leg contact.
Reward
    Gymnasium's shaping reward (closer to the pad, slower, upright, legs down; −0.3 per frame
    of main engine, −0.03 of a side engine; +100 landing, −100 crash). Paper appendix A.1.
Episode end
    Termination on landing at rest, crash or leaving the screen; truncation after 1000 steps.
Arguments
    ``render_mode`` (None, ``"human"``, ``"rgb_array"``) and any keyword of
    ``gymnasium.make("LunarLander-v3", ...)`` (``continuous``, ``gravity``, ``enable_wind``, ...).
Version history
    v0: initial release (LunarLander-v3).

>>> from forl_ma.envs import lunarlander_v0
>>> env = lunarlander_v0.parallel_env()
"""

from __future__ import annotations

from typing import Any

import gymnasium
from pettingzoo import AECEnv

from forl_ma.envs.gym_adapter import GymParallelEnv
from forl_ma.envs.pettingzoo_api import raw_aec, wrapped_aec

NAME = "lunarlander_v0"
metadata = {"name": NAME, "render_modes": ["human", "rgb_array"], "is_parallelizable": True}


def parallel_env(render_mode: str | None = None, **kwargs: Any) -> GymParallelEnv:
    """The parallel env; ``kwargs`` go to ``gymnasium.make("LunarLander-v3", ...)``."""
    return GymParallelEnv(gymnasium.make("LunarLander-v3", render_mode=render_mode, **kwargs), NAME)


def raw_env(render_mode: str | None = None, **kwargs: Any) -> AECEnv:
    """The AEC env: ``parallel_to_aec(parallel_env(...))``."""
    return raw_aec(parallel_env(render_mode=render_mode, **kwargs))


def env(render_mode: str | None = None, **kwargs: Any) -> AECEnv:
    """The AEC env with PettingZoo's standard wrappers."""
    return wrapped_aec(parallel_env(render_mode=render_mode, **kwargs))
