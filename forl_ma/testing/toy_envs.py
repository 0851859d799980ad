"""Tiny deterministic PettingZoo envs for tests, benchmarks of single pieces and examples.

- :class:`ToyEnv`: discrete and continuous agents, a step counter as observation, constant
  reward, an optional action mask; records the actions it received.
- :class:`ClockEnv`: agents observe a clock whose phase is random at reset; actions do not
  matter, so a policy that reads the clock has known forecastability (the probe tests).
- :class:`ConstantEnv`: one agent, constant observation and reward, never ends: an env that
  does no work, for timing what a wrapper adds.

All are ``pettingzoo.ParallelEnv`` and pass PettingZoo's parallel API test.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

__all__ = ["ClockEnv", "ConstantEnv", "ToyEnv"]


class ToyEnv(ParallelEnv):
    """Agents named ``d*`` have ``Discrete(3)`` actions, all others ``Box(2)`` in [-1, 1].

    Observation ``[step, sum of the agent's last action]`` (Box(2) in [-100, 100], float32);
    reward 1.0 per step for every agent; ``infos[agent]["sim_time"] = 3 s × step``; episodes
    truncate after ``length`` steps.

    Args:
        length: steps per episode.
        agents: agent names.
        action_mask: optional ``Discrete(3)`` mask (3 ints, 1 = allowed) put into every
            discrete agent's infos as ``"action_mask"`` (after reset and each step).
    """

    metadata = {"name": "toy_v0", "render_modes": [], "is_parallelizable": True}

    def __init__(self, length: int = 6, agents: Sequence[str] = ("d", "c"), action_mask: Sequence[int] | None = None):
        self.possible_agents = list(agents)
        self.agents: list[str] = []
        self.length = length
        self.render_mode = None
        self.action_mask = None if action_mask is None else np.asarray(action_mask, dtype=np.int8)
        self.action_masking = action_mask is not None  # infos carry "action_mask" (forl_ma.agents.masking)
        self._obs = {a: spaces.Box(-100, 100, (2,), np.float32) for a in agents}
        self._act = {
            a: (spaces.Discrete(3) if a.startswith("d") else spaces.Box(-1, 1, (2,), np.float32)) for a in agents
        }
        self.received: list[dict[str, Any]] = []  # actions the env received, per step

    def observation_space(self, agent: str) -> spaces.Space:
        return self._obs[agent]

    def action_space(self, agent: str) -> spaces.Space:
        return self._act[agent]

    def _info(self, agent: str) -> dict[str, Any]:
        info: dict[str, Any] = {"sim_time": 3.0 * self.t}
        if self.action_mask is not None and agent.startswith("d"):
            info["action_mask"] = self.action_mask.copy()
        return info

    def reset(self, seed: int | None = None, options: dict | None = None):
        self.t = 0
        self.agents = list(self.possible_agents)
        return {a: np.array([0.0, 0.0], np.float32) for a in self.agents}, {a: self._info(a) for a in self.agents}

    def step(self, actions: dict[str, Any]):
        self.received.append(actions)
        self.t += 1
        obs = {a: np.array([self.t, float(np.sum(actions[a]))], np.float32) for a in self.agents}
        rew = {a: 1.0 for a in self.agents}
        done = self.t >= self.length
        trunc = {a: done for a in self.agents}
        term = {a: False for a in self.agents}
        infos = {a: self._info(a) for a in self.agents}
        if done:
            self.agents = []
        return obs, rew, term, trunc, infos


class ClockEnv(ParallelEnv):
    """Agents observe a clock ``[cos(2πt/P), sin(2πt/P), noise...]``; actions do not matter.

    The clock's phase is drawn at reset; episodes last ``T`` steps (truncation); rewards are 0.

    Args:
        n_agents: agents ``agent_0`` … ``agent_{n-1}``.
        period: P, clock period [steps].
        T: steps per episode.
        n_actions: size of each agent's ``Discrete`` action space.
        noise_dims: standard-normal observation entries after the clock.
        obs_noise: standard deviation of noise added to the clock entries.
    """

    metadata = {"name": "clock_v0", "render_modes": [], "is_parallelizable": True}

    def __init__(
        self,
        n_agents: int = 1,
        period: int = 4,
        T: int = 50,
        n_actions: int = 4,
        noise_dims: int = 1,
        obs_noise: float = 0.0,
    ):
        self.possible_agents = [f"agent_{i}" for i in range(n_agents)]
        self.agents: list[str] = []
        self.period, self.T, self.n_actions = period, T, n_actions
        self.noise_dims, self.obs_noise = noise_dims, obs_noise
        self.render_mode = None
        self._obs = spaces.Box(-10, 10, (2 + noise_dims,), np.float32)
        self._act = spaces.Discrete(n_actions)
        self.rng = np.random.default_rng(0)
        self.t = 0

    def observation_space(self, agent: str) -> spaces.Space:
        return self._obs

    def action_space(self, agent: str) -> spaces.Space:
        return self._act

    def _ob(self) -> dict[str, np.ndarray]:
        ang = 2 * math.pi * self.t / self.period
        base = [math.cos(ang), math.sin(ang)]
        out = {}
        for a in self.agents:
            noise = self.rng.standard_normal(self.noise_dims)
            ob = np.concatenate([base, noise]).astype(np.float32)
            if self.obs_noise:
                ob[:2] += self.obs_noise * self.rng.standard_normal(2).astype(np.float32)
            out[a] = ob
        return out

    def reset(self, seed: int | None = None, options: dict | None = None):
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        self.agents = list(self.possible_agents)
        self.t = int(self.rng.integers(self.period))  # random phase at reset
        self.k = 0
        return self._ob(), {a: {} for a in self.agents}

    def step(self, actions: dict[str, Any]):
        for act in actions.values():
            value = np.int64(np.asarray(act).reshape(-1)[0])
            if not self._act.contains(value):
                raise ValueError(f"action {act!r} is outside {self._act}")
        self.t += 1
        self.k += 1
        obs = self._ob()
        done = self.k >= self.T
        rew = {a: 0.0 for a in self.agents}
        term = {a: False for a in self.agents}
        trunc = {a: done for a in self.agents}
        infos: dict[str, dict] = {a: {} for a in self.agents}
        if done:
            self.agents = []
        return obs, rew, term, trunc, infos


class ConstantEnv(ParallelEnv):
    """One agent ``agent_0``: a fixed Box(8) observation, ``Discrete(4)`` actions, reward 0.1,
    never terminates or truncates. Does no work per step."""

    metadata = {"name": "constant_v0", "render_modes": [], "is_parallelizable": True}
    possible_agents = ["agent_0"]

    def __init__(self) -> None:
        self.render_mode = None
        self.agents: list[str] = []
        self._obs_space = spaces.Box(-1.0, 1.0, (8,), np.float32)
        self._act_space = spaces.Discrete(4)
        self._obs = np.zeros(8, np.float32)

    def observation_space(self, agent: str) -> spaces.Space:
        return self._obs_space

    def action_space(self, agent: str) -> spaces.Space:
        return self._act_space

    def reset(self, seed: int | None = None, options: dict | None = None):
        self.agents = list(self.possible_agents)
        return {"agent_0": self._obs}, {"agent_0": {}}

    def step(self, actions: dict[str, Any]):
        return {"agent_0": self._obs}, {"agent_0": 0.1}, {"agent_0": False}, {"agent_0": False}, {"agent_0": {}}
