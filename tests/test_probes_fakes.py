"""Tiny envs and scripted policies with known forecastability, shared by the probe tests
(no tests in this file)."""

from __future__ import annotations

import math

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from forl_ma.probes.policies import CallablePolicy


class ClockEnv(ParallelEnv):
    """Agents observe a clock [cos(2πt/P), sin(2πt/P), noise...]; actions do not matter.
    Episodes last ``T`` steps (truncation)."""

    metadata = {"name": "clock_v0", "render_modes": [], "is_parallelizable": True}

    def __init__(self, n_agents=1, period=4, T=50, n_actions=4, noise_dims=1, obs_noise=0.0):
        self.possible_agents = [f"agent_{i}" for i in range(n_agents)]
        self.agents = []
        self.period, self.T, self.n_actions = period, T, n_actions
        self.noise_dims, self.obs_noise = noise_dims, obs_noise
        self.render_mode = None
        self._obs = spaces.Box(-10, 10, (2 + noise_dims,), np.float32)
        self._act = spaces.Discrete(n_actions)
        self.rng = np.random.default_rng(0)
        self.t = 0

    def observation_space(self, agent):
        return self._obs

    def action_space(self, agent):
        return self._act

    def _ob(self):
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

    def reset(self, seed=None, options=None):
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        self.agents = list(self.possible_agents)
        self.t = int(self.rng.integers(self.period))  # random phase at reset
        self.k = 0
        return self._ob(), {a: {} for a in self.agents}

    def step(self, actions):
        for a, act in actions.items():
            assert self._act.contains(np.int64(np.asarray(act).reshape(-1)[0])), act
        self.t += 1
        self.k += 1
        obs = self._ob()
        done = self.k >= self.T
        rew = {a: 0.0 for a in self.agents}
        term = {a: False for a in self.agents}
        trunc = {a: done for a in self.agents}
        infos = {a: {} for a in self.agents}
        if done:
            self.agents = []
        return obs, rew, term, trunc, infos


CYCLE = [0, 1, 2, 3]


def cycle_from_obs(obs, period=4):
    """Markov cycle policy: the phase is read off the clock part of the observation."""
    obs = np.asarray(obs)
    ang = np.arctan2(obs[..., 1], obs[..., 0])
    phase = np.round(ang / (2 * math.pi) * period).astype(np.int64) % period
    return np.asarray(CYCLE)[phase % len(CYCLE)]


def cycle_policy(period=4):
    return CallablePolicy(lambda o: cycle_from_obs(o, period), batched=True, name="cycle")


def iid_policy(n, seed=0):
    rng = np.random.default_rng(seed)
    return CallablePolicy(lambda o: rng.integers(n, size=len(o)), batched=True, markov=False, name="iid",
                          non_markov_reason="draws iid random actions")


def linear_softmax_policy(W):
    """p(·|s) = softmax(W s) (discrete, markov, mode action)."""
    W = np.asarray(W, dtype=np.float64)

    def probs(o):
        z = np.asarray(o, dtype=np.float64) @ W.T
        z -= z.max(axis=1, keepdims=True)
        e = np.exp(z)
        return e / e.sum(axis=1, keepdims=True)

    return CallablePolicy(lambda o: probs(o).argmax(axis=1), probs_fn=probs, batched=True, name="linsoftmax")


def linear_gaussian_policy(W):
    """Continuous policy with mean W s (markov)."""
    W = np.asarray(W, dtype=np.float64)
    f = lambda o: np.asarray(o, dtype=np.float64) @ W.T  # noqa: E731
    return CallablePolicy(f, probs_fn=f, batched=True, continuous=True, name="lingauss")
