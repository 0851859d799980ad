"""Evaluate a policy on a PettingZoo env: r_env per episode and Internal Forecast accuracy IF(h).

IF(h): the share of steps t whose announced (A_t, Â_{t+1}, …, Â_{t+h−1}) equals the executed
(A_t, …, A_{t+h−1}), over the steps whose window ends inside the episode; h = 2..L (the FoRL
wrapper's ledger reports each closed window in ``infos[agent]["forecast_hits"]``). For
continuous actions ERR(h) = mean Σ_{k=1}^{h−1} ‖Â^{(k)}_t − A_{t+k}‖₂ instead.

The episodes run through the one rollout loop, :func:`forl_ma.runs.rollout.rollout`.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Callable
from typing import Any

import numpy as np
from pettingzoo import ParallelEnv

from forl_ma.envs.spec import EnvSpec, build_env
from forl_ma.forl import ForecastStats
from forl_ma.probes.policies import ControllerPolicy
from forl_ma.runs.rollout import as_policies, rollout
from forl_ma.runs.teams import Team

__all__ = ["evaluate_policy"]


def evaluate_policy(
    model: Any,
    env: EnvSpec | Callable[[], ParallelEnv],
    episodes: int = 20,
    deterministic: bool = True,
    seed: int = 0,
) -> dict:
    """Run ``episodes`` episodes (episode i resets with ``seed + i``).

    Args:
        model: the policy: a :class:`~forl_ma.runs.teams.Team` (what ``load_run`` gives for a
            run with partners or groups), an SB3 model (one set of parameters for every agent), a
            :class:`~forl_ma.probes.policies.ProbePolicy`, ``{agent: policy}``, or scripted
            controllers as a callable ``make(env) -> {agent: controller}`` whose controllers
            have ``act(observation, info) -> action`` and optionally ``reset()`` (e.g.
            ``lambda env: make_controllers(env.unwrapped, "max_pressure")``).
        env: the env's :class:`~forl_ma.envs.spec.EnvSpec` (a FoRL spec for FoRL models), or
            a zero-argument callable building it.
        episodes: ≥ 1.
        deterministic: act with the policy's mode (else sample).
        seed: reset seed of episode 0.
    Returns:
        dict with ``r_env_mean``, ``r_env_std``, ``r_env_per_episode`` (mean over agents of each
        agent's episode sum of r_env), ``r_env_per_agent`` ({agent: mean episode r_env}, every
        agent, trained or partner), ``IF`` / ``ERR`` {h: value}, ``episode_length_mean``,
        and ``episode_metrics`` (per episode, when the env reports ``infos[agent]["episode_metrics"]``).
    """
    if episodes < 1:
        raise ValueError(f"episodes must be ≥ 1, got {episodes}")
    env_ = build_env(env) if isinstance(env, EnvSpec) else env()
    try:
        agents = list(env_.possible_agents)
        if isinstance(model, Team):  # a team run: its groups' models and its partners, every agent
            policies = as_policies(model.policies(env_), agents, deterministic=deterministic)
        elif hasattr(model, "predict") or isinstance(model, dict):
            policies = as_policies(model, agents, deterministic=deterministic)
        else:  # scripted controllers: make(env) -> {agent: controller}
            policies = {a: ControllerPolicy(c) for a, c in model(env_).items()}
        returns, lengths, metrics = [], [], []
        per_agent: dict[str, list[float]] = defaultdict(list)
        stats = ForecastStats()
        ep_ret: dict[str, float] = defaultdict(float)
        for step in rollout(env_, policies, episodes=episodes, seed=seed):
            _accumulate(step.agents, step.infos, step.rewards, ep_ret, stats)
            if step.episode_over:
                returns.append(float(np.mean(list(ep_ret.values()))))
                for a, r in ep_ret.items():
                    per_agent[a].append(r)
                lengths.append(step.t + 1)
                ep_metrics = {a: i["episode_metrics"] for a, i in step.infos.items() if "episode_metrics" in i}
                if ep_metrics:
                    metrics.append(ep_metrics)
                ep_ret = defaultdict(float)
    finally:
        env_.close()
    result = {
        "episodes": episodes,
        "deterministic": deterministic,
        "seed": seed,
        "r_env_mean": float(np.mean(returns)),
        "r_env_std": float(np.std(returns)),
        "r_env_per_episode": returns,
        "r_env_per_agent": {a: float(np.mean(per_agent[a])) for a in agents if a in per_agent},
        "episode_length_mean": float(np.mean(lengths)),
        stats.prefix: stats.rates(),
    }
    if metrics:
        result["episode_metrics"] = metrics
    return result


def _accumulate(agents, infos, rewards, ep_ret, stats: ForecastStats) -> None:
    """Add one step's r_env and IF outcomes."""
    for a in agents:
        info = infos.get(a, {})
        ep_ret[a] += float(info.get("r_env", rewards.get(a, 0.0)))
        stats.add_info(info)
