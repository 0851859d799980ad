"""Scaling RC's κ to an env's own reward: a rule that works on envs you did not write.

κ is in reward units (eq. 8): the same κ that is a gentle nudge on LunarLander (per-step rewards
of a few units) can dwarf the reward of an env whose steps earn hundredths, and then the cheapest
way to collect r* = r_env + r_pred is to stop acting — the policy collapses onto one action and
forecasts itself perfectly. The rule here sets κ so that the largest forecast penalty one step can
carry, κ Σ_{k=1}^{L−1} β^{k−1} (every forecast for the step wrong), is a chosen ``share`` of the
env's typical per-step reward magnitude, measured as the mean |r_env| per agent-step of a
uniformly random policy. ``share`` = 0.2 is where we start; report IF together with the executed
action's entropy, so a collapsed policy is visible.

Which reward scale: :func:`random_reward_scale` (mean |r_env| per agent-step) follows the reward's
size but also counts any constant part of it — a per-step time penalty that no policy can change.
On such envs (pursuit's −0.1 "urgency" reward per step) the penalty it allows is large against
what learning can gain, and collapsing onto one action (r_pred → 0, r_env no worse than random)
becomes the easiest improvement. :func:`random_return_scale` measures instead how much the
random policy's episode returns differ (their standard deviation, per step of an episode): a
constant offset does not change it, so κ follows the part of the reward that behaviour controls.
Use it for envs with a per-step cost or offset; both plug into :func:`suggest_kappa`.

λ (LC, eq. 10) gets no rule of its own: LC trains the forecast heads on the actions taken and
does not itself reward a predictable executed action (that is RC), and its gradient is of the
same order as PPO's, not larger (``benchmarks/lc_gradient_norms.py`` on pursuit, L = 5, λ = 0.5:
‖λ ∇L_forecast‖ ≈ 0.5 × ‖∇(PPO policy loss + entropy bonus)‖ on the policy network at the start).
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


def random_return_scale(env_fn: Callable[[], ParallelEnv], episodes: int = 30, seed: int = 0) -> float:
    """Spread of a uniformly random policy's episode returns, per step: std over (episode, agent)
    of the agent's episode return, divided by the mean episode length (offset-free, unlike
    :func:`random_reward_scale`).

    Args:
        env_fn: builds the env (not FoRL-wrapped).
        episodes: episodes to sample (episode i resets with ``seed + i``), ≥ 2.
        seed: seeds the resets and the action sampling.
    Returns:
        the return spread [reward units per agent and step]; > 0.
    Raises:
        ValueError: ``episodes`` < 2, or every episode returned the same (no spread to follow).
    """
    if episodes < 2:
        raise ValueError(f"episodes must be ≥ 2 to measure a spread, got {episodes}")
    env = env_fn()
    returns: list[float] = []
    steps = 0
    try:
        for agent in env.possible_agents:
            env.action_space(agent).seed(seed)
        for episode in range(episodes):
            env.reset(seed=seed + episode)
            ret = dict.fromkeys(env.possible_agents, 0.0)
            while env.agents:
                _, rewards, _, _, _ = env.step({a: env.action_space(a).sample() for a in env.agents})
                for a, r in rewards.items():
                    ret[a] += float(r)
                steps += 1
            returns.extend(ret.values())
    finally:
        env.close()
    spread = float(np.std(returns))
    if not (spread > 0) or steps == 0:
        raise ValueError("every random episode returned the same: there is no return spread to set kappa from")
    return spread / (steps / episodes)
