"""One PettingZoo ``ParallelEnv`` with auto-reset and partners, speaking in per-group arrays.

This is what a vec-env worker runs (in-process or in a worker process). The env's agents are
split into *trained* agents, ordered in groups (each group becomes SB3 slots of one policy), and
*partner* agents, which act inside the runner from a given policy (see
:mod:`forl_ma.agents.partners`). Every call returns plain picklable data.

SB3 conventions per trained slot: ``infos[i]["terminal_observation"]``,
``"TimeLimit.truncated"`` and a Monitor-style ``"episode"`` entry ({"r": return, "l": length,
"t": wall s}). An agent that leaves before the rest of its env is done keeps its slot "dead"
until the env ends: zero observation, zero reward, ``done=True`` every step (no bootstrapping, no
episode entry), ``infos[i]["dead"] = True``.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from pettingzoo import ParallelEnv

from forl_ma.agents.masking import declares_action_masks
from forl_ma.agents.partners import Partner, PartnerSpec, RandomPartner, resolve_partner

EnvFactory = Callable[[], ParallelEnv]

#: One group's result of a reset: (observations [n_agents, *obs_shape], infos per agent).
GroupReset = tuple[np.ndarray, list[dict]]
#: One group's result of a step: (observations, rewards [n_agents], dones [n_agents], infos).
GroupStep = tuple[np.ndarray, np.ndarray, np.ndarray, list[dict]]


def group_by_spaces(env: ParallelEnv, agents: Sequence[str]) -> dict[str, list[str]]:
    """Group ``agents`` by identical (observation space, action space), in ``agents`` order.

    A group is named after its agents' common name stem (``"pursuer"`` for ``pursuer_0``,
    ``pursuer_1``), or ``group_<k>`` where stems are empty or clash.

    Args:
        env: the env whose ``observation_space(a)`` / ``action_space(a)`` are compared.
        agents: the agents to group.
    Returns:
        ``{group name: [agents]}`` (JSON-able).
    """
    keyed: list[tuple[tuple[Any, Any], list[str]]] = []
    for a in agents:
        key = (env.observation_space(a), env.action_space(a))
        for known, members in keyed:
            if known == key:
                members.append(a)
                break
        else:
            keyed.append((key, [a]))
    stems = [_common_stem(members) for _, members in keyed]
    out: dict[str, list[str]] = {}
    for k, ((_, members), stem) in enumerate(zip(keyed, stems)):
        name = stem if stem and stems.count(stem) == 1 else f"group_{k}"
        out[name] = members
    return out


def _common_stem(names: Sequence[str]) -> str:
    prefix = names[0]
    for n in names[1:]:
        while not n.startswith(prefix):
            prefix = prefix[:-1]
    if len(names) == 1:
        prefix = prefix.rstrip("0123456789")
    return prefix.rstrip("_-. 0123456789")


class EnvRunner:
    """One env copy: trained agents in groups, partners acting in place, auto-reset.

    Args:
        env_fn: builds the env.
        groups: ``{group: [agents]}`` of trained agents; ``"auto"``: every agent without a
            partner, grouped by spaces (:func:`group_by_spaces`); ``None``: all of them in one
            group ``"agents"`` (they must share spaces).
        partners: ``{agent: spec}`` for agents acting from a given policy.
    Raises:
        ValueError: unknown or duplicate agents, a group with mixed spaces, an agent with neither a
            group nor a partner.
    """

    def __init__(
        self,
        env_fn: EnvFactory,
        groups: Mapping[str, Sequence[str]] | str | None = None,
        partners: Mapping[str, PartnerSpec] | None = None,
    ):
        self.env = env_fn()
        possible = list(self.env.possible_agents)
        partners = dict(partners or {})
        unknown = [a for a in partners if a not in possible]
        if unknown:
            raise ValueError(f"partner agents {unknown} are not in the env's possible_agents {possible}")
        free = [a for a in possible if a not in partners]
        if groups == "auto":
            groups = group_by_spaces(self.env, free)
        elif groups is None:
            groups = {"agents": free}
        elif isinstance(groups, str):
            raise ValueError(f"groups must be a mapping, 'auto' or None, got {groups!r}")
        self.groups: dict[str, list[str]] = {str(g): list(m) for g, m in groups.items()}
        self._check_groups(possible, partners)
        self.partners: dict[str, Partner] = {
            a: resolve_partner(spec, a, self.env.observation_space(a), self.env.action_space(a), self.env)
            for a, spec in partners.items()
        }
        self._partner_index = {a: possible.index(a) for a in self.partners}
        self._group_agents = list(self.groups.values())
        self._zero_obs = []
        for members in self._group_agents:
            space = self.env.observation_space(members[0])
            self._zero_obs.append(np.zeros(space.shape, dtype=space.dtype))
        n = sum(len(m) for m in self._group_agents)
        self._ret = np.zeros(n)
        self._len = np.zeros(n, dtype=np.int64)
        self._t0 = time.time()
        self._last_obs: dict = {}
        self._last_infos: dict = {}

    def _check_groups(self, possible: list[str], partners: Mapping[str, Any]) -> None:
        seen: dict[str, str] = {}
        for g, members in self.groups.items():
            if not members:
                raise ValueError(f"group {g!r} has no agents")
            for a in members:
                if a not in possible:
                    raise ValueError(f"agent {a!r} of group {g!r} is not in the env's possible_agents {possible}")
                if a in partners:
                    raise ValueError(f"agent {a!r} is both trained (group {g!r}) and a partner")
                if a in seen:
                    raise ValueError(f"agent {a!r} is in two groups: {seen[a]!r} and {g!r}")
                seen[a] = g
            ref = (self.env.observation_space(members[0]), self.env.action_space(members[0]))
            for a in members[1:]:
                spaces_a = (self.env.observation_space(a), self.env.action_space(a))
                if spaces_a != ref:
                    raise ValueError(
                        f"parameter sharing (one policy per group) needs identical spaces; in group {g!r} "
                        f"agent {a!r} has "
                        f"{spaces_a[0]} / {spaces_a[1]} but {members[0]!r} has {ref[0]} / {ref[1]} "
                        "(use groups='auto' or GroupedVecEnv to give each kind of agent its own policy)"
                    )
        idle = [a for a in possible if a not in seen and a not in partners]
        if idle:
            raise ValueError(f"agents {idle} are neither trained nor given a partner policy")

    def describe(self) -> dict:
        """Groups, their spaces, the render mode and whether the env reports action masks
        (``action_masking``, see :mod:`forl_ma.agents.masking`): what the vec env builds its slots from."""
        return {
            "possible_agents": list(self.env.possible_agents),
            "groups": {g: list(m) for g, m in self.groups.items()},
            "spaces": {
                g: (self.env.observation_space(m[0]), self.env.action_space(m[0])) for g, m in self.groups.items()
            },
            "render_mode": getattr(self.env, "render_mode", None),
            "action_masking": declares_action_masks(self.env),
        }

    def reset(self, seed: int | None, options: dict | None) -> list[GroupReset]:
        obs, infos = self.env.reset(seed=seed, options=options or None)
        self._ret[:] = 0.0
        self._len[:] = 0
        self._remember(obs, infos)
        for a, partner in self.partners.items():
            if isinstance(partner, RandomPartner):
                partner.seed(seed, self._partner_index[a])
            elif callable(reset := getattr(partner, "reset", None)):
                reset()
        return [(self._stack(obs, g), [dict(infos.get(a, {})) for a in m]) for g, m in enumerate(self._group_agents)]

    def step(self, actions: Sequence[Sequence[Any]]) -> list[GroupStep]:
        """Step with one action per trained agent (``actions[g][k]`` for group g's k-th agent)."""
        live = set(self.env.agents)
        joint = {
            a: partner.act(self._last_obs.get(a), self._last_infos.get(a, {}))
            for a, partner in self.partners.items()
            if a in live
        }
        for members, acts in zip(self._group_agents, actions):
            for a, act in zip(members, acts):
                if a in live:
                    joint[a] = act
        obs, rew, term, trunc, infos = self.env.step(joint)
        self._remember(obs, infos)
        finished = not self.env.agents
        out: list[Any] = []  # GroupStep per group (observations filled in after an auto-reset)
        slot = 0
        for g, members in enumerate(self._group_agents):
            n = len(members)
            rewards = np.zeros(n, dtype=np.float32)
            dones = np.zeros(n, dtype=bool)
            out_infos: list[dict] = []
            for k, a in enumerate(members):
                i = slot + k
                if a not in live:  # dead slot
                    dones[k] = True
                    out_infos.append({"dead": True, "agent": a})
                    continue
                info = dict(infos.get(a, {}))
                info["agent"] = a
                rewards[k] = rew.get(a, 0.0)
                self._ret[i] += rewards[k]
                self._len[i] += 1
                if term.get(a, False) or trunc.get(a, False):
                    dones[k] = True
                    info["terminal_observation"] = obs.get(a, self._zero_obs[g])
                    info["TimeLimit.truncated"] = bool(trunc.get(a, False) and not term.get(a, False))
                    info["episode"] = {"r": float(self._ret[i]), "l": int(self._len[i]), "t": time.time() - self._t0}
                out_infos.append(info)
            out.append((None if finished else self._stack(obs, g), rewards, dones, out_infos))
            slot += n
        if finished:  # whole env finished: auto-reset
            resets = self.reset(None, None)
            out = [(r_obs, rw, dn, inf) for (r_obs, r_infos), (_, rw, dn, inf) in zip(resets, out)]
            for (_, r_infos), (_, _, _, inf) in zip(resets, out):
                for info, r_info in zip(inf, r_infos):
                    info["reset_info"] = r_info
        return out

    def render(self):
        return self.env.render()

    def get_attr(self, name: str):
        return getattr(self.env, name)

    def set_attr(self, name: str, value: Any):
        setattr(self.env, name, value)

    def env_method(self, name: str, args, kwargs):
        return getattr(self.env, name)(*args, **kwargs)

    def close(self):
        self.env.close()

    def _remember(self, obs: dict, infos: dict) -> None:
        if self.partners:
            self._last_obs = obs
            self._last_infos = infos

    def _stack(self, obs: dict, g: int) -> np.ndarray:
        zero = self._zero_obs[g]
        return np.stack([np.asarray(obs.get(a, zero)) for a in self._group_agents[g]])
