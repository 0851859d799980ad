"""Tiny deterministic PettingZoo envs for unit tests of single pieces."""

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv


class ToyEnv(ParallelEnv):
    """Agents 'd' (Discrete(3)) and 'c' (Box(2) in [-1, 1]); obs = [step, last action sum];
    reward 1.0 per step for every agent; episodes truncate after ``length`` steps."""

    metadata = {"name": "toy_v0", "render_modes": [], "is_parallelizable": True}

    def __init__(self, length=6, agents=("d", "c")):
        self.possible_agents = list(agents)
        self.agents = []
        self.length = length
        self.render_mode = None
        self._obs = {a: spaces.Box(-100, 100, (2,), np.float32) for a in agents}
        self._act = {a: (spaces.Discrete(3) if a.startswith("d") else spaces.Box(-1, 1, (2,), np.float32)) for a in agents}
        self.received = []  # actions the env received, per step

    def observation_space(self, agent):
        return self._obs[agent]

    def action_space(self, agent):
        return self._act[agent]

    def reset(self, seed=None, options=None):
        self.t = 0
        self.agents = list(self.possible_agents)
        return {a: np.array([0.0, 0.0], np.float32) for a in self.agents}, {a: {"sim_time": 0.0} for a in self.agents}

    def step(self, actions):
        self.received.append(actions)
        self.t += 1
        obs = {a: np.array([self.t, float(np.sum(actions[a]))], np.float32) for a in self.agents}
        rew = {a: 1.0 for a in self.agents}
        done = self.t >= self.length
        trunc = {a: done for a in self.agents}
        term = {a: False for a in self.agents}
        infos = {a: {"sim_time": 3.0 * self.t} for a in self.agents}
        if done:
            self.agents = []
        return obs, rew, term, trunc, infos
