"""One rollout loop for every consumer: evaluation, the GLOSA table and probe recording.

:func:`rollout` steps a PettingZoo ``ParallelEnv`` with one policy per agent (one object may
serve several agents: their observations are batched, as parameter sharing trains them) and
hands every step to the caller as a :class:`Step`. Policies speak one interface,
:class:`~forl_ma.probes.policies.ProbePolicy` (``act(obs_batch, infos) -> PolicyOutput``);
:func:`as_policies` turns SB3 models, run models, callables and scripted controllers into it.

Observations reach the policy in the shape the env gives them (a (7, 7, 3) image stays an
image), stacked along a new first axis. A FoRL agent whose policy reports per-head
probabilities sends an :class:`~forl_ma.forl.Announcement`: the augmented action together with
the policy's probability of each announced element, which the FoRL wrapper publishes with the
forecast (receivers that filter by confidence read them).

Episode k resets with ``seed + k``; an episode ends when no agent is left or every agent that
acted is terminated or truncated.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from pettingzoo import ParallelEnv

from forl_ma.forl.wrapper import Announcement, FoRLWrapper
from forl_ma.probes.policies import PolicyOutput, ProbePolicy, as_probe_policy, stack_observations

__all__ = ["Step", "rollout", "as_policies", "find_forl_wrapper"]


@dataclass
class Step:
    """One env step as the loop saw it.

    Attributes:
        episode: episode index (0-based; its reset seed is ``seed + episode``).
        t: step index within the episode.
        agents: the agents that acted, in batch order.
        obs: ``{agent: observation}`` the policies saw.
        outputs: ``{agent: (PolicyOutput, row)}``: the batch output of the agent's policy and
            the agent's row in it.
        actions: ``{agent: action}`` sent to the env (without the probabilities).
        rewards, terminations, truncations, infos, next_obs: what ``env.step`` returned.
        episode_over: True on the last step of the episode.
    """

    episode: int
    t: int
    agents: list[str]
    obs: dict[str, Any]
    outputs: dict[str, tuple[PolicyOutput, int]]
    actions: dict[str, Any]
    rewards: dict[str, float]
    terminations: dict[str, bool]
    truncations: dict[str, bool]
    infos: dict[str, dict]
    next_obs: dict[str, Any]
    episode_over: bool


def find_forl_wrapper(env) -> FoRLWrapper | None:
    """The :class:`~forl_ma.forl.FoRLWrapper` in ``env``'s wrapper chain (or an object with its
    ``forl_agents`` and ``split_observation``), else None."""
    e = env
    for _ in range(32):
        if isinstance(e, FoRLWrapper) or (hasattr(e, "forl_agents") and hasattr(e, "split_observation")):
            return e
        nxt = getattr(e, "env", None)
        if nxt is None or nxt is e:
            return None
        e = nxt
    return None


def as_policies(policy: Any, agents: list[str], deterministic: bool = True) -> dict[str, ProbePolicy]:
    """``{agent: ProbePolicy}`` for ``agents``.

    Args:
        policy: one policy for every agent (an SB3 model, a ProbePolicy, a callable
            ``obs -> action``), or a mapping ``{agent: policy}`` (objects shared between
            agents stay shared, so their observations are batched).
        agents: the env's possible agents.
        deterministic: SB3 models act with the mode (else they sample).
    Raises:
        KeyError: a mapping without a policy for some agent.
    """
    given = policy if isinstance(policy, Mapping) else {a: policy for a in agents}
    missing = [a for a in agents if a not in given]
    if missing:
        raise KeyError(f"no policy for agents {missing}; policies given for {sorted(given)}")
    cache: dict[int, ProbePolicy] = {}
    out = {}
    for a in agents:
        p = given[a]
        if id(p) not in cache:
            cache[id(p)] = as_probe_policy(p, deterministic=deterministic)
        out[a] = cache[id(p)]
    return out


def _announcement(out: PolicyOutput, row: int, action: np.ndarray) -> Announcement | None:
    """The action with its per-element probabilities, when the policy reports per-head ones."""
    if out.probs is None or action.ndim != 1:
        return None
    probs = np.asarray(out.probs[row])
    if probs.ndim != 2 or probs.shape[0] != action.shape[0]:
        return None
    return Announcement(action, probs[np.arange(action.shape[0]), action].astype(np.float64))


def rollout(
    env: ParallelEnv,
    policies: Mapping[str, ProbePolicy],
    *,
    episodes: int | None = None,
    steps: int | None = None,
    seed: int = 0,
) -> Iterator[Step]:
    """Step ``env`` with ``policies`` and yield every :class:`Step`.

    Args:
        env: a PettingZoo ParallelEnv (FoRL-wrapped or not).
        policies: ``{agent: ProbePolicy}`` (see :func:`as_policies`).
        episodes: stop after this many episodes; steps: stop after this many env steps
            (cutting the last episode). At least one must be given.
        seed: reset seed of episode 0; episode k resets with ``seed + k`` (policies'
            ``reset(seed)`` too).
    Yields:
        one :class:`Step` per env step.
    """
    if episodes is None and steps is None:
        raise ValueError("rollout needs episodes or steps")
    forl = find_forl_wrapper(env)
    forl_agents = set(forl.forl_agents) if forl is not None else set()
    shared = {id(p): p for p in policies.values()}
    episode, done_steps = 0, 0
    while (episodes is None or episode < episodes) and (steps is None or done_steps < steps):
        obs, infos = env.reset(seed=int(seed + episode))
        for p in shared.values():
            p.reset(seed=int(seed + episode))
        t = 0
        while env.agents and (steps is None or done_steps < steps):
            live = [a for a in env.agents if a in obs]
            groups: dict[int, list[str]] = {}
            for a in live:
                groups.setdefault(id(policies[a]), []).append(a)
            outputs: dict[str, tuple[PolicyOutput, int]] = {}
            for agents in groups.values():
                batch = stack_observations([obs[a] for a in agents])  # each policy sees its own shapes
                out = policies[agents[0]].act(batch, infos=[dict(infos.get(a, {})) for a in agents])
                for j, a in enumerate(agents):
                    outputs[a] = (out, j)
            actions, sent = {}, {}
            for a, (out, j) in outputs.items():
                act = out.actions[j]
                actions[a] = int(act) if np.ndim(act) == 0 else act
                ann = _announcement(out, j, np.asarray(act)) if a in forl_agents else None
                sent[a] = ann if ann is not None else actions[a]
            next_obs, rewards, terms, truncs, next_infos = env.step(sent)
            done_steps += 1
            over = not env.agents or all(bool(terms.get(a, False)) or bool(truncs.get(a, False)) for a in live)
            yield Step(episode, t, live, obs, outputs, actions, rewards, terms, truncs, next_infos, next_obs, over)
            obs, infos = next_obs, next_infos
            t += 1
            if over:
                break
        episode += 1
