"""Evaluate a policy on a PettingZoo env: r_env per episode and Internal Forecast accuracy IF(h).

IF(h) (docs/glossary.md): the share of steps t whose announced (A_t, Â_{t+1}, …, Â_{t+h−1}) equals the
executed (A_t, …, A_{t+h−1}), over the steps whose window ends inside the episode; h = 2..L.
For continuous actions ERR(h) = mean Σ_{k=1}^{h−1} ‖Â^{(k)}_t − A_{t+k}‖₂ instead.
"""

from __future__ import annotations

from collections import defaultdict
from typing import Any, Callable

import numpy as np
from pettingzoo import ParallelEnv

from forl_ma.forl import Announcement, ForecastStats


def _categorical_distribution(model: Any, obs_batch: np.ndarray):
    """The policy's distribution for ``obs_batch`` if it has categorical heads, else None."""
    policy = getattr(model, "policy", None)
    if policy is None or not hasattr(policy, "get_distribution"):
        return None
    import torch as th

    with th.no_grad():
        obs_t, _ = policy.obs_to_tensor(obs_batch)
        dist = policy.get_distribution(obs_t)
    if not hasattr(dist, "distribution") or isinstance(dist.distribution, th.distributions.Normal):
        return None
    return dist


def _chosen_probabilities(dist, actions: np.ndarray) -> np.ndarray:
    import torch as th

    from forl_ma.agents.loss_conditioning import forecast_logits

    with th.no_grad():
        probs = th.softmax(forecast_logits(dist, actions.shape[1]), dim=-1)  # (B, L, n)
        chosen = th.as_tensor(actions, dtype=th.long).unsqueeze(-1)
        return probs.gather(-1, chosen).squeeze(-1).cpu().numpy()


def predict_with_probabilities(model: Any, obs_batch: np.ndarray, deterministic: bool = True):
    """``(actions, probabilities or None)`` from **one** forward pass: what ``model.predict``
    returns, and for multi-categorical FoRL heads the policy's probability of each announced
    action, shape (B, L). Other models fall back to ``model.predict`` and None."""
    dist = _categorical_distribution(model, obs_batch)
    if dist is None:
        return model.predict(obs_batch, deterministic=deterministic)[0], None
    import torch as th

    with th.no_grad():
        actions = dist.get_actions(deterministic=deterministic).cpu().numpy()
    actions = actions.reshape((-1, *model.action_space.shape))
    probs = _chosen_probabilities(dist, actions) if actions.ndim == 2 else None
    return actions, probs


def evaluate_policy(
    model: Any,
    env_fn: Callable[[], ParallelEnv],
    episodes: int = 20,
    deterministic: bool = True,
    seed: int = 0,
) -> dict:
    """Run ``episodes`` episodes (episode i resets with ``seed + i``) with a shared-parameter policy.

    Args:
        model: anything with SB3's ``predict(obs_batch, deterministic=...)``; or scripted
            controllers: a callable ``make(env) -> {agent: controller}`` whose controllers
            have ``act(observation, info) -> action`` and optionally ``reset()`` (e.g.
            ``lambda env: make_controllers(env.unwrapped, "max_pressure")``).
        env_fn: builds the env (a FoRLWrapper for FoRL models).
    Returns:
        dict with ``r_env_mean``, ``r_env_std``, ``r_env_per_episode`` (mean over agents of each
        agent's episode sum of r_env), ``IF`` / ``ERR`` {h: value}, ``episode_length_mean``,
        and ``episode_metrics`` (per episode, when the env reports ``infos[agent]["episode_metrics"]``).
    """
    if episodes < 1:
        raise ValueError(f"episodes must be ≥ 1, got {episodes}")
    env = env_fn()
    controllers = None if hasattr(model, "predict") else model(env)
    returns, lengths, metrics = [], [], []
    stats = ForecastStats()
    try:
        for ep in range(episodes):
            obs, infos = env.reset(seed=seed + ep)
            for ctrl in (controllers or {}).values():
                getattr(ctrl, "reset", lambda: None)()
            ep_ret: dict[str, float] = defaultdict(float)
            steps = 0
            last_infos: dict = {}
            while env.agents:
                agents = list(env.agents)
                if controllers is not None:
                    actions = [controllers[a].act(obs[a], infos.get(a, {})) for a in agents]
                else:
                    batch = np.stack([np.asarray(obs[a]) for a in agents])
                    if hasattr(env, "forl_agents") and getattr(env, "channel", None) is not None:
                        actions, probs = predict_with_probabilities(model, batch, deterministic)
                        if probs is not None:  # the probabilities travel with the announced actions
                            actions = [Announcement(actions[i], probs[i]) if a in env.forl_agents else actions[i]
                                       for i, a in enumerate(agents)]
                    else:
                        actions, _ = model.predict(batch, deterministic=deterministic)
                obs, rewards, _, _, infos = env.step({a: actions[i] for i, a in enumerate(agents)})
                steps += 1
                _accumulate(agents, infos, rewards, ep_ret, stats)
                last_infos = infos
            returns.append(float(np.mean(list(ep_ret.values()))))
            lengths.append(steps)
            ep_metrics = {a: i["episode_metrics"] for a, i in last_infos.items() if "episode_metrics" in i}
            if ep_metrics:
                metrics.append(ep_metrics)
    finally:
        env.close()
    result = {
        "episodes": episodes,
        "deterministic": deterministic,
        "seed": seed,
        "r_env_mean": float(np.mean(returns)),
        "r_env_std": float(np.std(returns)),
        "r_env_per_episode": returns,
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
