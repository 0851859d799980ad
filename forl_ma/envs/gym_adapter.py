"""Any Gymnasium env as a one-agent PettingZoo ``ParallelEnv``.

Single-agent tasks are the degenerate one-agent case of the library: the adapter keeps the
Gymnasium env's spaces, reward, termination, truncation, seeding and ``rgb_array`` rendering
unchanged and only renames them into PettingZoo's per-agent dictionaries. The one-agent env
modules (``lunarlander_v0``, ``highway_v0``) build their ``parallel_env`` with it and their
``raw_env`` / ``env`` with :mod:`forl_ma.envs.pettingzoo_api`, as every ``_v0`` module does.
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from pettingzoo import ParallelEnv

DEFAULT_AGENT = "agent_0"


class GymParallelEnv(ParallelEnv):
    """Wrap one ``gymnasium.Env`` as a ``ParallelEnv`` with a single agent.

    Args:
        gym_env: the environment to adapt (already constructed, with its ``render_mode``).
        name: PettingZoo metadata name, e.g. ``"lunarlander_v0"``.
        agent: the id of the only agent.

    After an episode ends (terminated or truncated) ``agents`` is empty, as PettingZoo
    requires; call :meth:`reset` to start the next one.
    """

    def __init__(self, gym_env: gymnasium.Env, name: str, agent: str = DEFAULT_AGENT):
        self.gym_env = gym_env
        self.metadata = {
            "name": name,
            "render_modes": list(gym_env.metadata.get("render_modes", [])),
            "render_fps": gym_env.metadata.get("render_fps"),
            "is_parallelizable": True,
        }
        self.render_mode = gym_env.render_mode
        self.possible_agents = [agent]
        self.agents: list[str] = []
        self._observation_space = gym_env.observation_space
        self._action_space = gym_env.action_space

    def observation_space(self, agent: str) -> gymnasium.Space:
        self._check_agent(agent)
        return self._observation_space

    def action_space(self, agent: str) -> gymnasium.Space:
        self._check_agent(agent)
        return self._action_space

    def reset(self, seed: int | None = None, options: dict | None = None):
        obs, info = self.gym_env.reset(seed=seed, options=options)
        if seed is not None:
            self._action_space.seed(seed)
        self.agents = list(self.possible_agents)
        agent = self.possible_agents[0]
        return {agent: obs}, {agent: info}

    def step(self, actions: dict[str, Any]):
        if not self.agents:
            raise RuntimeError("step() called on a finished episode; call reset() first")
        agent = self.possible_agents[0]
        unknown = set(actions) - {agent}
        if unknown or agent not in actions:
            raise KeyError(
                f"actions must be a dict with exactly the key {agent!r}; got keys {sorted(map(str, actions))}"
            )
        obs, reward, terminated, truncated, info = self.gym_env.step(actions[agent])
        if terminated or truncated:
            self.agents = []
        return (
            {agent: obs},
            {agent: float(reward)},
            {agent: bool(terminated)},
            {agent: bool(truncated)},
            {agent: info},
        )

    def render(self) -> np.ndarray | None:
        return self.gym_env.render()

    def close(self) -> None:
        self.gym_env.close()

    def state(self) -> np.ndarray:
        raise NotImplementedError("a one-agent adapter has no global state beyond the observation")

    def _check_agent(self, agent: str) -> None:
        if agent not in self.possible_agents:
            raise KeyError(f"unknown agent {agent!r}; this env has {self.possible_agents}")
