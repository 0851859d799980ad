"""LunarLander-v3 (Gymnasium, Box2D) as a one-agent PettingZoo parallel env.

Agent ``"agent_0"``; observation ``Box(8,)`` (x, y, ẋ, ẏ, θ, θ̇, left/right leg contact);
action ``Discrete(4)`` (noop, left engine, main engine, right engine). Paper appendix A.1.
"""

from __future__ import annotations

import gymnasium
from pettingzoo.utils import parallel_to_aec

from forl_ma.envs.gym_adapter import GymParallelEnv

NAME = "lunarlander_v0"


class raw_env(GymParallelEnv):  # noqa: N801 - PettingZoo naming convention
    """LunarLander-v3 with one agent. ``kwargs`` go to ``gymnasium.make`` (e.g. ``continuous``)."""

    metadata = {"name": NAME, "render_modes": ["human", "rgb_array"], "is_parallelizable": True}

    def __init__(self, render_mode: str | None = None, **kwargs):
        super().__init__(gymnasium.make("LunarLander-v3", render_mode=render_mode, **kwargs), NAME)


def parallel_env(render_mode: str | None = None, **kwargs) -> raw_env:
    return raw_env(render_mode=render_mode, **kwargs)


def env(render_mode: str | None = None, **kwargs):
    """AEC version (PettingZoo convention)."""
    return parallel_to_aec(parallel_env(render_mode=render_mode, **kwargs))
