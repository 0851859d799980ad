"""Scaling RC's κ to an env's own reward: a rule that works on envs you did not write.

κ is in reward units (eq. 8): the same κ that is a gentle nudge on LunarLander (per-step rewards
of a few units) can dwarf the reward of an env whose steps earn hundredths, and then the cheapest
way to collect r* = r_env + r_pred is to stop acting — the policy collapses onto one action and
forecasts itself perfectly. The rule here sets κ so that the largest forecast penalty one step can
carry, κ Σ_{k=1}^{L−1} β^{k−1} (every forecast for the step wrong), is a chosen ``share`` of the
env's typical per-step reward magnitude, measured as the mean |r_env| per agent-step of a
uniformly random policy. ``share`` = 0.2 is where we start; report IF together with the executed
action's entropy, so a collapsed policy is visible.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from pettingzoo import ParallelEnv


def random_reward_scale(env_fn: Callable[[], ParallelEnv], steps: int = 2000, seed: int = 0) -> float:
    """Mean |r_env| per agent-step of a uniformly random policy on the raw env.

    Args:
        env_fn: builds the env (not FoRL-wrapped).
        steps: env steps to sample (episodes are reset with ``seed``, ``seed + 1``, …).
        seed: seeds the resets and the action sampling.
    Returns:
        the mean absolute reward [reward units per agent and step]; > 0.
    Raises:
        ValueError: if every sampled reward is 0 (no scale to follow: choose κ by hand).
    """
    env = env_fn()
    total, count, episode = 0.0, 0, 0
    try:
        env.reset(seed=seed)
        for agent in env.possible_agents:
            env.action_space(agent).seed(seed)
        for _ in range(steps):
            if not env.agents:
                episode += 1
                env.reset(seed=seed + episode)
            _, rewards, _, _, _ = env.step({a: env.action_space(a).sample() for a in env.agents})
            total += float(np.sum(np.abs(list(rewards.values()))))
            count += len(rewards)
    finally:
        env.close()
    if count == 0 or total == 0.0:
        raise ValueError("the random policy earned no reward at all: there is no reward scale to set kappa from")
    return total / count


def suggest_kappa(reward_scale: float, horizon: int, beta: float = 1.0, share: float = 0.2) -> float:
    """κ such that a step whose every forecast was wrong costs ``share`` × ``reward_scale``.

    κ Σ_{k=1}^{L−1} β^{k−1} = share · reward_scale (the bound on |r_pred_t| of eq. 8).

    Args:
        reward_scale: typical |r_env| per agent-step, e.g. from :func:`random_reward_scale`.
        horizon: L ≥ 2 (with L = 1 nothing is forecast and κ has no effect).
        beta: β ∈ (0, 1].
        share: the fraction of the reward scale the worst forecast penalty may reach.
    Returns:
        κ ≥ 0 [reward units per mismatching forecast].
    """
    if horizon < 2:
        raise ValueError(f"kappa needs horizon L ≥ 2 (nothing is forecast at L = {horizon})")
    if not (reward_scale > 0 and np.isfinite(reward_scale)):
        raise ValueError(f"reward_scale must be a finite number > 0, got {reward_scale!r}")
    if not (0 < beta <= 1):
        raise ValueError(f"beta must be in (0, 1], got {beta!r}")
    if not (share >= 0 and np.isfinite(share)):
        raise ValueError(f"share must be a finite number ≥ 0, got {share!r}")
    weights = sum(beta ** (k - 1) for k in range(1, horizon))
    return share * reward_scale / weights
