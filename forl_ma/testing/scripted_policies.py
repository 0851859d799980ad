"""Scripted probe policies with known forecastability, for :class:`~forl_ma.testing.toy_envs.ClockEnv`.

- :func:`cycle_policy`: reads the clock's phase and plays ``CYCLE`` (Markov, perfectly
  forecastable from the observation).
- :func:`iid_policy`: iid random actions (not Markov, unforecastable).
- :func:`linear_softmax_policy` / :func:`linear_gaussian_policy`: linear discrete / continuous
  policies of the observation.
"""

from __future__ import annotations

import math

import numpy as np

from forl_ma.probes.policies import CallablePolicy

__all__ = [
    "CYCLE",
    "ZeroActionPartner",
    "cycle_from_obs",
    "cycle_policy",
    "first_action",
    "iid_policy",
    "linear_gaussian_policy",
    "linear_softmax_policy",
]

#: the actions :func:`cycle_policy` plays at clock phases 0, 1, 2, 3
CYCLE = [0, 1, 2, 3]


def cycle_from_obs(obs: np.ndarray, period: int = 4) -> np.ndarray:
    """The cycle action for observations ``obs`` (..., ≥ 2): phase read off the clock entries."""
    obs = np.asarray(obs)
    ang = np.arctan2(obs[..., 1], obs[..., 0])
    phase = np.round(ang / (2 * math.pi) * period).astype(np.int64) % period
    return np.asarray(CYCLE)[phase % len(CYCLE)]


def cycle_policy(period: int = 4) -> CallablePolicy:
    """Markov policy playing ``CYCLE[phase]`` (batched)."""
    return CallablePolicy(lambda o: cycle_from_obs(o, period), batched=True, name="cycle")


def iid_policy(n: int, seed: int = 0) -> CallablePolicy:
    """iid uniform actions in ``range(n)`` from a generator seeded with ``seed`` (not Markov)."""
    rng = np.random.default_rng(seed)
    return CallablePolicy(
        lambda o: rng.integers(n, size=len(o)),
        batched=True,
        markov=False,
        name="iid",
        non_markov_reason="draws iid random actions",
    )


def linear_softmax_policy(W: np.ndarray) -> CallablePolicy:
    """Discrete Markov policy p(·|s) = softmax(W s), acting with the mode; ``W`` (n_actions, obs_dim)."""
    W = np.asarray(W, dtype=np.float64)

    def probs(o: np.ndarray) -> np.ndarray:
        z = np.asarray(o, dtype=np.float64) @ W.T
        z -= z.max(axis=1, keepdims=True)
        e = np.exp(z)
        return e / e.sum(axis=1, keepdims=True)

    return CallablePolicy(lambda o: probs(o).argmax(axis=1), probs_fn=probs, batched=True, name="linsoftmax")


def linear_gaussian_policy(W: np.ndarray) -> CallablePolicy:
    """Continuous Markov policy with mean ``W s``; ``W`` (action_dim, obs_dim)."""
    W = np.asarray(W, dtype=np.float64)

    def mean(o: np.ndarray) -> np.ndarray:
        return np.asarray(o, dtype=np.float64) @ W.T

    return CallablePolicy(mean, probs_fn=mean, batched=True, continuous=True, name="lingauss")


def first_action(obs, info) -> int:
    """A scripted partner ``(obs, info) -> action`` for ``Discrete`` agents: always action 0
    (``--partner AGENT=forl_ma.testing.scripted_policies:first_action``)."""
    return 0


class ZeroActionPartner:
    """A partner built from the env (``--partner AGENT=forl_ma.testing.scripted_policies:ZeroActionPartner``
    builds ``ZeroActionPartner(env, agent)``): the lowest ``Discrete`` action, or the zero vector
    of a ``Box``, clipped to the bounds."""

    def __init__(self, env, agent: str):
        space = env.action_space(agent)
        if hasattr(space, "n"):
            self.action: object = int(getattr(space, "start", 0))
        else:
            self.action = np.clip(np.zeros(space.shape, dtype=space.dtype), space.low, space.high)

    def act(self, obs, info):
        return self.action
