"""SB3 ``VecEnv`` over copies of a PettingZoo ``ParallelEnv``: parameter sharing across agents.

Every (env copy, trained agent) pair is one slot of the VecEnv, so a policy trained on it is
shared by all trained agents, which must therefore have identical observation and action spaces
(agents of different kinds: :class:`~forl_ma.agents.groups.GroupedVecEnv`, one policy per group).
Agents given a partner policy (``partners=``) act inside the env runner and get no slot: a mixed
team of trained agents beside scripted, random or pre-trained partners
(:mod:`forl_ma.agents.partners`).

With ``subprocess=True`` each env copy lives in its own worker process: libsumo holds one
simulation per process, so SUMO envs need this to run several simulations at once. Workers are
kept in step (:mod:`forl_ma.agents.workers`): after a failure every later ``step`` raises the
same :class:`WorkerError` until ``reset()``, which replaces the failed copy; a dead worker is a
:class:`WorkerError` naming it and its exit signal.

SB3 conventions: ``infos[i]["terminal_observation"]``, ``"TimeLimit.truncated"``, a
Monitor-style ``"episode"`` entry ({"r": return, "l": length, "t": wall s}); ``infos[i]["agent"]``
and ``["env_index"]`` name the slot. An agent that leaves before the rest of its env is done
keeps its slot "dead" until the env ends: zero observation, zero reward, ``done=True`` every
step (no bootstrapping, no episode entry), ``infos[i]["dead"] = True``.

Action masks (:mod:`forl_ma.agents.masking`): when the env declares ``action_masking``, the
masks of every slot's current observation come from the last step's infos and are answered
here, sb3-contrib style, without a call into the env copies: ``env_method("action_masks")``
(one flat row per slot), :meth:`ParallelVecEnv.action_masks` ((num_envs, size) bool) and
``has_attr("action_masks")``. An env without masks pays nothing and ``has_attr`` says False.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from forl_ma.agents.env_runner import EnvFactory
from forl_ma.agents.masking import MASKS_METHOD, SlotMasks
from forl_ma.agents.partners import PartnerSpec, describe_partner, to_wire
from forl_ma.agents.workers import WorkerError, WorkerPool

__all__ = ["EnvFactory", "ParallelVecEnv", "WorkerError", "partner_kwargs"]


def partner_kwargs(agents: Sequence[str] | None, partners: Mapping[Any, PartnerSpec] | None) -> dict:
    """Runner options for trained ``agents`` and ``partners`` keyed by agent or tuple of agents.

    Args:
        agents: the trained agents, or ``None`` for every agent without a partner.
        partners: ``{agent: spec}`` or ``{(agent, ...): spec}`` (one spec for a group of agents).
    Returns:
        ``{"partners": {agent: wire spec}}`` plus ``{"trained": [...]}`` when ``agents`` is given.
    Raises:
        ValueError: an agent given two partners, or duplicates in ``agents``.
    """
    flat: dict[str, PartnerSpec] = {}
    for key, spec in (partners or {}).items():
        wire = to_wire(spec)
        for agent in key if isinstance(key, tuple) else (key,):
            if agent in flat:
                raise ValueError(f"agent {agent!r} is given two partner policies")
            flat[agent] = wire
    out: dict[str, Any] = {"partners": flat}
    if agents is not None:
        agents = list(agents)
        if not agents:
            raise ValueError("agents=[] leaves nothing to train")
        dupes = sorted({a for a in agents if agents.count(a) > 1})
        if dupes:
            raise ValueError(f"duplicate trained agents: {dupes}")
        out["trained"] = agents
    return out


class ParallelVecEnv(VecEnv):
    """Vectorise ``len(env_fns)`` copies of a ParallelEnv into ``copies × trained agents`` SB3 slots.

    Args:
        env_fns: zero-argument callables building one env each (picklable for subprocesses).
        subprocess: run each env copy in its own worker process.
        start_method: multiprocessing start method for workers (default ``"forkserver"``,
            which keeps a libsumo already loaded in the parent out of the workers).
        agents: the trained agents (slots), in slot order; default every agent without a partner.
            Every other agent needs a partner.
        partners: ``{agent or (agent, ...): partner spec}``: agents acting from a given policy
            (callable ``(obs, info) -> action``, object with ``.act``, ``"random"``, SB3 model,
            run folder path; see :mod:`forl_ma.agents.partners`).
    Raises:
        ValueError: trained agents with different spaces, unknown agents, agents with neither.
        WorkerError: an env copy failed to build (``subprocess=True``).
        RuntimeError: workers started from a script without a main guard.

    Slot order: env 0's trained agents, then env 1's, …; :attr:`slot_agents` names them.
    ``seed(s)`` makes env i reset with seed ``s + i``.
    """

    def __init__(
        self,
        env_fns: Sequence[EnvFactory],
        subprocess: bool = False,
        start_method: str | None = None,
        agents: Sequence[str] | None = None,
        partners: Mapping[Any, PartnerSpec] | None = None,
    ):
        if not env_fns:
            raise ValueError("ParallelVecEnv needs at least one env factory")
        kw = partner_kwargs(agents, partners)
        self._partner_names = {a: describe_partner(spec) for a, spec in kw["partners"].items()}
        trained = kw.pop("trained", None)
        kw["groups"] = None if trained is None else {"agents": trained}
        self._pool = WorkerPool(env_fns, kw, subprocess=subprocess, start_method=start_method)
        try:
            descs = self._pool.call("describe")
        except BaseException:
            self._pool.close()
            raise
        self.slot_agents: list[tuple[int, str]] = []
        self._env_slices: list[slice] = []
        ((obs_space, act_space),) = descs[0]["spaces"].values()
        for e, desc in enumerate(descs):
            (members,) = desc["groups"].values()
            (spaces_e,) = desc["spaces"].values()
            if spaces_e != (obs_space, act_space):
                self._pool.close()
                raise ValueError(f"env copy {e} has spaces {spaces_e}, copy 0 has {(obs_space, act_space)}")
            start = len(self.slot_agents)
            self._env_slices.append(slice(start, start + len(members)))
            self.slot_agents.extend((e, a) for a in members)
        self._render_mode = descs[0]["render_mode"]
        self.n_env_copies = len(descs)
        self._env_seeds: list[int] | None = None
        self._actions: np.ndarray | None = None
        super().__init__(len(self.slot_agents), obs_space, act_space)
        self._masks = SlotMasks(act_space, any(d.get("action_masking", False) for d in descs), self.num_envs)

    @property
    def action_masking(self) -> bool:
        """The slots' actions are masked: the env reports ``action_mask`` and the action space is
        Discrete or MultiDiscrete."""
        return self._masks.enabled

    def action_masks(self) -> np.ndarray:
        """Masks of every slot's current observation, (num_envs, n or sum(nvec)) bool.

        Raises:
            AttributeError: the env reports no masks (see :attr:`action_masking`).
        """
        return self._masks.current()

    def grouping(self) -> dict:
        """``{"groups": {"agents": [trained agents]}, "partners": {agent: description}}``
        (JSON-able; the same shape as :meth:`GroupedVecEnv.grouping`, for run folders)."""
        return {"groups": {"agents": [a for e, a in self.slot_agents if e == 0]}, "partners": dict(self._partner_names)}

    @property
    def closed(self) -> bool:
        return self._pool.closed

    @property
    def processes(self) -> list:
        """The worker processes (``subprocess=True``), one per env copy."""
        return self._pool.processes

    # SB3 VecEnv API -----------------------------------------------------------
    def seed(self, seed: int | None = None) -> list[int | None]:
        if seed is None:
            seed = int(np.random.randint(0, np.iinfo(np.uint32).max, dtype=np.uint32))  # noqa: NPY002 (SB3's VecEnv.seed)
        self._env_seeds = [seed + i for i in range(self.n_env_copies)]
        return list(self._env_seeds)

    def reset(self) -> np.ndarray:
        seeds: list[int | None] = [None] * self.n_env_copies if self._env_seeds is None else list(self._env_seeds)
        args = [(seeds[e], self._options[self._env_slices[e].start] or None) for e in range(self.n_env_copies)]
        results = self._pool.reset(args)
        self._env_seeds = None
        self._reset_options()
        obs = []
        for e, ((o, infos),) in enumerate(results):
            obs.append(o)
            for k, info in enumerate(infos):
                self.reset_infos[self._env_slices[e].start + k] = info
        self._masks.update(self.reset_infos)
        return np.concatenate(obs)

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self):
        if self._actions is None:
            raise RuntimeError("step_async must come before step_wait")
        actions, self._actions = self._actions, None
        results = self._pool.call("step", [([actions[s]],) for s in self._env_slices], advances=True)
        obs = np.concatenate([r[0][0] for r in results])
        rewards = np.concatenate([r[0][1] for r in results])
        dones = np.concatenate([r[0][2] for r in results])
        infos: list[dict] = []
        for e, ((_, _, _, env_infos),) in enumerate(results):
            for info in env_infos:
                info["env_index"] = e
                infos.append(info)
        self._masks.update(infos)
        return obs, rewards, dones, infos

    def close(self) -> None:
        self._pool.close()

    def get_images(self) -> Sequence[np.ndarray | None]:
        return self._pool.call("render")

    def _env_indices(self, indices) -> list[int]:
        return [self.slot_agents[s][0] for s in self._get_indices(indices)]

    def _call_envs(self, cmd: str, args: tuple, indices) -> list[Any]:
        envs = self._env_indices(indices)
        unique = sorted(set(envs))
        values = dict(zip(unique, self._pool.call(cmd, [args] * len(unique), envs=unique)))
        return [values[e] for e in envs]

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        if attr_name == "render_mode" and not hasattr(self, "num_envs"):
            return [self._render_mode] * len(self.slot_agents)
        if attr_name == MASKS_METHOD:  # sb3-contrib's is_masking_supported: answered here
            self._masks.current()
            return [self.action_masks for _ in self._get_indices(indices)]
        return self._call_envs("get_attr", (attr_name,), indices)

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        self._call_envs("set_attr", (attr_name, value), indices)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        if method_name == MASKS_METHOD:  # sb3-contrib's get_action_masks: from the last infos
            return self._masks.rows(self._get_indices(indices))
        return self._call_envs("env_method", (method_name, method_args, method_kwargs), indices)

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def _get_indices(self, indices):
        if indices is None:
            return range(len(self.slot_agents))
        if isinstance(indices, int):
            return [indices]
        return indices
