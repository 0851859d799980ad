"""Agents of different kinds: one shared policy per group of identical spaces, trained in lockstep.

One set of env copies (in-process or one worker process each) serves every group; each group
gets its own SB3 ``VecEnv`` facade (:attr:`GroupedVecEnv.vec_envs`) with that group's spaces and
``copies × group size`` slots, so each group trains its own SB3 model with parameter sharing
inside the group and no padding across groups. The envs step once every group has submitted
its actions. :func:`learn_groups` runs each group's unchanged ``model.learn()`` in its own thread
with that barrier, all with the same ``n_steps``, so the rollouts line up step for step.

>>> genv = GroupedVecEnv([make_env] * 2, groups="auto", partners={"evader_0": "random"})
>>> models = {g: PPO("MlpPolicy", venv, n_steps=128) for g, venv in genv.vec_envs.items()}
>>> learn_groups(models, total_timesteps=20_000)
>>> genv.grouping()  # JSON-able: {"groups": {...}, "partners": {...}}

Single-threaded use (evaluation, scripts): :meth:`GroupedVecEnv.reset` and
:meth:`GroupedVecEnv.step` take and return one entry per group.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from pettingzoo import ParallelEnv
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvWrapper

from forl_ma.agents.env_runner import EnvFactory, group_by_spaces
from forl_ma.agents.masking import MASKS_METHOD, SlotMasks
from forl_ma.agents.partners import PartnerSpec, describe_partner
from forl_ma.agents.vec_env import partner_kwargs
from forl_ma.agents.workers import WorkerPool

__all__ = ["GroupVecEnv", "GroupedVecEnv", "group_agents", "learn_groups"]


def group_agents(
    env: ParallelEnv | Callable[[], ParallelEnv],
    agents: Sequence[str] | None = None,
    partners: Mapping[Any, PartnerSpec] | None = None,
) -> dict[str, list[str]]:
    """Group agents by identical (observation space, action space) (what ``groups="auto"`` does).

    Args:
        env: an env, or a factory (the env it builds is closed again).
        agents: the agents to group; default every possible agent without a partner.
        partners: partner specs keyed by agent or tuple of agents (only their keys are used).
    Returns:
        ``{group name: [agents]}`` in ``possible_agents`` order, named after the agents' common
        stem (``"pursuer"``) or ``group_<k>``; JSON-able.
    """
    built = not isinstance(env, ParallelEnv)
    e: Any = env() if built else env
    try:
        taken = set(partner_kwargs(None, {k: None for k in (partners or {})})["partners"])
        chosen = list(agents) if agents is not None else [a for a in e.possible_agents if a not in taken]
        return group_by_spaces(e, chosen)
    finally:
        if built:
            e.close()


class _GroupsStopped(Exception):
    """Raised in a group's thread when another group stopped or failed (ends its ``learn``)."""


class GroupedVecEnv:
    """Env copies whose trained agents form groups, each with its own SB3 VecEnv facade.

    Args:
        env_fns: zero-argument env factories, one per copy (picklable for worker processes).
        groups: ``{group: [agents]}`` (agents of one group must share spaces) or ``"auto"``
            (:func:`group_agents` over every agent without a partner).
        partners: ``{agent or (agent, ...): partner spec}`` for agents acting from a given policy
            (see :mod:`forl_ma.agents.partners`); they get no slot.
        subprocess, start_method: as for :class:`~forl_ma.agents.vec_env.ParallelVecEnv`.
    Raises:
        ValueError: mixed spaces within a group, unknown/duplicate agents, agents with neither a
            group nor a partner (a :class:`~forl_ma.agents.workers.WorkerError` carrying it with
            ``subprocess=True``).

    Attributes:
        groups: ``{group: [agents]}`` as used (JSON-able).
        vec_envs: ``{group: GroupVecEnv}``: slot ``e · len(group) + k`` is copy e's k-th agent.
    """

    def __init__(
        self,
        env_fns: Sequence[EnvFactory],
        groups: Mapping[str, Sequence[str]] | str = "auto",
        partners: Mapping[Any, PartnerSpec] | None = None,
        subprocess: bool = False,
        start_method: str | None = None,
    ):
        if not env_fns:
            raise ValueError("GroupedVecEnv needs at least one env factory")
        if isinstance(groups, str) and groups != "auto":
            raise ValueError(f"groups must be a mapping {{group: [agents]}} or 'auto', got {groups!r}")
        kw = partner_kwargs(None, partners)
        self._partner_names = {a: describe_partner(s) for a, s in kw["partners"].items()}
        kw["groups"] = groups if isinstance(groups, str) else {g: list(m) for g, m in groups.items()}
        self._pool = WorkerPool(env_fns, kw, subprocess=subprocess, start_method=start_method)
        try:
            descs = self._pool.call("describe")
            for e, d in enumerate(descs[1:], start=1):
                if d["groups"] != descs[0]["groups"] or d["spaces"] != descs[0]["spaces"]:
                    raise ValueError(f"env copy {e} has groups {d['groups']}, copy 0 has {descs[0]['groups']}")
        except BaseException:
            self._pool.close()
            raise
        self.groups: dict[str, list[str]] = descs[0]["groups"]
        self.n_env_copies = len(descs)
        self._names = list(self.groups)
        self._render_mode = descs[0]["render_mode"]
        self._action_masking = any(d.get("action_masking", False) for d in descs)
        self._env_seeds: list[int] | None = None
        self._options: dict | None = None
        self._lock = threading.RLock()  # one pool user at a time (group threads share it)
        self._cond = threading.Condition(self._lock)
        self._lockstep = False
        self._pending: dict[str, Any] = {}
        self._pending_kind: str | None = None
        self._generation = 0
        self._outcome: tuple[Any, BaseException | None] = (None, None)
        self._stop: BaseException | None = None
        self.vec_envs: dict[str, GroupVecEnv] = {g: GroupVecEnv(self, g, *descs[0]["spaces"][g]) for g in self._names}

    # single-threaded API -------------------------------------------------------------------
    def grouping(self) -> dict:
        """``{"groups": {group: [agents]}, "partners": {agent: description}}`` (JSON-able)."""
        return {"groups": {g: list(m) for g, m in self.groups.items()}, "partners": dict(self._partner_names)}

    def seed(self, seed: int | None = None) -> list[int]:
        """Env copy i resets with ``seed + i`` at the next reset (random base when ``None``)."""
        if seed is None:
            seed = int(np.random.randint(0, np.iinfo(np.uint32).max, dtype=np.uint32))  # noqa: NPY002 (SB3's VecEnv.seed)
        self._env_seeds = [seed + i for i in range(self.n_env_copies)]
        return list(self._env_seeds)

    def set_options(self, options: dict | None) -> None:
        """Reset options for every copy at the next reset."""
        self._options = options

    def reset(self) -> dict[str, np.ndarray]:
        """Reset every copy; returns ``{group: observations [slots, *obs_shape]}``."""
        return {g: obs for g, (obs, _) in self._reset().items()}

    def step(self, actions: Mapping[str, np.ndarray]) -> dict[str, tuple]:
        """Step every copy with ``{group: actions [slots, ...]}``; returns ``{group: (obs,
        rewards, dones, infos)}`` in SB3's VecEnv conventions.

        Raises:
            KeyError: a group missing from ``actions``.
            WorkerError: an env copy failed (then every step raises until :meth:`reset`).
        """
        missing = [g for g in self._names if g not in actions]
        if missing:
            raise KeyError(f"actions for groups {missing} missing; groups: {self._names}")
        with self._lock:
            per_env = []
            for e in range(self.n_env_copies):
                per_env.append(([np.asarray(actions[g])[self._slice(g, e)] for g in self._names],))
            results = self._pool.call("step", per_env, advances=True)
        out: dict[str, tuple] = {}
        for gi, g in enumerate(self._names):
            parts = [r[gi] for r in results]
            infos: list[dict] = []
            for e, part in enumerate(parts):
                for info in part[3]:
                    info["env_index"] = e
                    infos.append(info)
            out[g] = (
                np.concatenate([p[0] for p in parts]),
                np.concatenate([p[1] for p in parts]),
                np.concatenate([p[2] for p in parts]),
                infos,
            )
        return out

    def close(self) -> None:
        """Close every env copy (and so every group's facade)."""
        with self._lock:
            self._pool.close()

    @property
    def closed(self) -> bool:
        return self._pool.closed

    @property
    def processes(self) -> list:
        """The worker processes (``subprocess=True``), one per env copy."""
        return self._pool.processes

    # internals --------------------------------------------------------------------------------
    def _slice(self, group: str, env: int) -> slice:
        n = len(self.groups[group])
        return slice(env * n, (env + 1) * n)

    def _reset(self) -> dict[str, tuple[np.ndarray, list[dict]]]:
        with self._lock:
            seeds: list[int | None] = [None] * self.n_env_copies if self._env_seeds is None else list(self._env_seeds)
            results = self._pool.reset([(seeds[e], self._options) for e in range(self.n_env_copies)])
            self._env_seeds, self._options = None, None
        return {
            g: (np.concatenate([r[gi][0] for r in results]), [i for r in results for i in r[gi][1]])
            for gi, g in enumerate(self._names)
        }

    def _call(self, cmd: str, args: tuple, envs: list[int]) -> list[Any]:
        unique = sorted(set(envs))
        with self._lock:
            values = dict(zip(unique, self._pool.call(cmd, [args] * len(unique), envs=unique)))
        return [values[e] for e in envs]

    def _run(self, kind: str, pending: Mapping[str, Any]) -> dict:
        return self._reset() if kind == "reset" else self.step(pending)

    def _submit(self, group: str, kind: str, payload: Any) -> Any:
        """A facade's reset/step: run it once every group has submitted its own (lockstep)."""
        with self._cond:
            if not self._lockstep:
                if len(self._names) == 1:
                    return self._run(kind, {group: payload})[group]
                raise RuntimeError(
                    f"group {group!r} stepped alone: the groups of a GroupedVecEnv step together; train "
                    "them with learn_groups(models, ...) or call GroupedVecEnv.reset()/step({group: actions})"
                )
            if self._stop is not None:
                raise _GroupsStopped(str(self._stop))
            if group in self._pending:
                raise RuntimeError(f"group {group!r} submitted twice before the others (one thread per group)")
            if self._pending and self._pending_kind != kind:
                other = next(iter(self._pending))
                err = RuntimeError(
                    f"groups out of step: {group!r} called {kind} while {other!r} called "
                    f"{self._pending_kind} (all groups need the same n_steps)"
                )
                self._stop_all(err)
                raise err
            self._pending[group] = payload
            self._pending_kind = kind
            generation = self._generation
            if len(self._pending) == len(self._names):
                pending, self._pending = self._pending, {}
                try:
                    self._outcome = (self._run(kind, pending), None)
                except BaseException as exc:  # noqa: BLE001 - every group sees (and re-raises) the same error
                    self._outcome = (None, exc)
                self._generation += 1
                self._cond.notify_all()
            else:
                while self._generation == generation and self._stop is None:
                    self._cond.wait()
                if self._generation == generation:
                    self._pending.pop(group, None)
                    raise _GroupsStopped(str(self._stop))
            results, failure = self._outcome
        if failure is not None:
            raise failure
        return results[group]

    def _stop_all(self, reason: BaseException) -> None:
        with self._cond:
            if self._stop is None:
                self._stop = reason
            self._cond.notify_all()


class GroupVecEnv(VecEnv):
    """One group's SB3 ``VecEnv`` view of a :class:`GroupedVecEnv` (built by it, not by users).

    ``reset``/``step`` wait until every group has submitted (see :func:`learn_groups`);
    ``seed``/``set_options``/``close`` act on the shared env copies. Action masks of the group's
    slots are answered as :class:`~forl_ma.agents.vec_env.ParallelVecEnv` does
    (``env_method("action_masks")``, :meth:`action_masks`; see :mod:`forl_ma.agents.masking`).
    """

    def __init__(self, owner: GroupedVecEnv, group: str, observation_space, action_space):
        self.owner = owner
        self.group = group
        self.agents = list(owner.groups[group])
        self._actions: np.ndarray | None = None
        n = owner.n_env_copies * len(self.agents)
        self.slot_agents = [(e, a) for e in range(owner.n_env_copies) for a in self.agents]
        super().__init__(n, observation_space, action_space)
        self._masks = SlotMasks(action_space, owner._action_masking, n)

    @property
    def action_masking(self) -> bool:
        """The group's actions are masked (the env reports masks, the space is discrete)."""
        return self._masks.enabled

    def action_masks(self) -> np.ndarray:
        """Masks of every slot's current observation, (num_envs, n or sum(nvec)) bool."""
        return self._masks.current()

    def seed(self, seed: int | None = None) -> list[int | None]:
        seeds: list[int | None] = list(self.owner.seed(seed))
        return seeds

    def set_options(self, options: list[dict] | dict | None = None) -> None:
        self.owner.set_options(options[0] if isinstance(options, list) else options)

    def reset(self) -> np.ndarray:
        obs, infos = self.owner._submit(self.group, "reset", None)
        self.reset_infos = infos
        self._masks.update(infos)
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self):
        if self._actions is None:
            raise RuntimeError("step_async must come before step_wait")
        actions, self._actions = self._actions, None
        result = self.owner._submit(self.group, "step", actions)
        self._masks.update(result[3])
        return result

    def close(self) -> None:
        self.owner.close()

    def get_images(self) -> Sequence[np.ndarray | None]:
        return self.owner._call("render", (), list(range(self.owner.n_env_copies)))

    def _envs(self, indices) -> list[int]:
        if indices is None:
            indices = range(self.num_envs)
        elif isinstance(indices, int):
            indices = [indices]
        return [self.slot_agents[i][0] for i in indices]

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        if attr_name == "render_mode" and not hasattr(self, "num_envs"):
            return [self.owner._render_mode] * (self.owner.n_env_copies * len(self.agents))
        if attr_name == MASKS_METHOD:  # sb3-contrib's is_masking_supported: answered here
            self._masks.current()
            return [self.action_masks for _ in self._envs(indices)]
        return self.owner._call("get_attr", (attr_name,), self._envs(indices))

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        self.owner._call("set_attr", (attr_name, value), self._envs(indices))

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        if method_name == MASKS_METHOD:  # sb3-contrib's get_action_masks: from the last infos
            return self._masks.rows(
                range(self.num_envs) if indices is None else [indices] if isinstance(indices, int) else indices
            )
        return self.owner._call("env_method", (method_name, method_args, method_kwargs), self._envs(indices))

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._envs(indices)]


def _facade(model: OnPolicyAlgorithm) -> GroupVecEnv | None:
    venv = model.get_env()
    while isinstance(venv, VecEnvWrapper):
        venv = venv.venv
    return venv if isinstance(venv, GroupVecEnv) else None


def learn_groups(
    models: Mapping[str, OnPolicyAlgorithm],
    total_timesteps: int,
    callbacks: Mapping[str, Any] | None = None,
    **learn_kwargs: Any,
) -> dict[str, OnPolicyAlgorithm]:
    """Train one on-policy SB3 model per group of one :class:`GroupedVecEnv`, in lockstep.

    Each model's own ``learn()`` runs unchanged in its own thread; the envs step when every group
    has submitted its actions. ``total_timesteps`` counts agent steps over all groups (one group:
    exactly SB3's count) and is rounded up to whole rollouts: every group collects the same
    number of rollouts of ``n_steps`` env steps, i.e. ``rollouts · n_steps · slots(group)`` steps.

    Args:
        models: ``{group: model}`` for every group, each built on ``genv.vec_envs[group]``
            (SB3 wrappers such as ``VecNormalize`` around it are fine), all with one ``n_steps``.
        total_timesteps: agent steps to train, summed over groups (> 0).
        callbacks: ``{group: SB3 callback}`` (optional, per group).
        **learn_kwargs: passed to every ``learn`` (e.g. ``reset_num_timesteps``, ``tb_log_name``).
    Returns:
        ``models``, trained. A group whose callback stops training early stops every group.
    Raises:
        ValueError: models not covering the groups of one GroupedVecEnv, different ``n_steps``,
            ``total_timesteps`` ≤ 0.
        TypeError: an off-policy model (DQN, SAC, …).
        WorkerError / any exception a group's ``learn`` raised (the first one; the other groups
            are stopped first).
    """
    if total_timesteps <= 0:
        raise ValueError(f"total_timesteps must be > 0, got {total_timesteps}")
    if not models:
        raise ValueError("learn_groups needs one model per group, got none")
    callbacks = dict(callbacks or {})
    facades: dict[str, GroupVecEnv] = {}
    for g, model in models.items():
        if not isinstance(model, OnPolicyAlgorithm):
            raise TypeError(
                f"group {g!r}: learn_groups trains on-policy SB3 models (PPO, A2C, …), got {type(model).__name__}"
            )
        facade = _facade(model)
        if facade is None:
            raise ValueError(f"group {g!r}: the model's env is not a GroupedVecEnv group (use genv.vec_envs[{g!r}])")
        if facade.group != g:
            raise ValueError(f"models[{g!r}] was built on group {facade.group!r}'s vec env")
        facades[g] = facade
    owners = {id(f.owner) for f in facades.values()}
    if len(owners) != 1:
        raise ValueError("all models must be built on the groups of one GroupedVecEnv")
    owner = next(iter(facades.values())).owner
    missing = [g for g in owner.groups if g not in models]
    if missing:
        raise ValueError(f"groups {missing} have no model; every group must train (or be a partner)")
    unknown = [g for g in callbacks if g not in models]
    if unknown:
        raise ValueError(f"callbacks for unknown groups {unknown}; groups: {list(owner.groups)}")
    n_steps = {g: m.n_steps for g, m in models.items()}
    if len(set(n_steps.values())) != 1:
        raise ValueError(f"all groups need the same n_steps to step together, got {n_steps}")
    steps = next(iter(n_steps.values()))
    rollouts = math.ceil(total_timesteps / (steps * sum(f.num_envs for f in facades.values())))
    errors: dict[str, BaseException] = {}

    def run(g: str) -> None:
        try:
            models[g].learn(rollouts * steps * facades[g].num_envs, callback=callbacks.get(g), **learn_kwargs)
        except _GroupsStopped:
            pass
        except BaseException as exc:  # noqa: BLE001 - re-raised by the main thread
            errors[g] = exc
            owner._stop_all(exc)
        else:
            owner._stop_all(_GroupsStopped(f"group {g!r} finished"))

    with owner._cond:
        if owner._lockstep:
            raise RuntimeError("learn_groups is already running on this GroupedVecEnv")
        owner._lockstep, owner._stop, owner._pending = True, None, {}
    threads = [threading.Thread(target=run, args=(g,), name=f"learn_groups[{g}]", daemon=True) for g in models]
    try:
        for t in threads:
            t.start()
        for t in threads:
            while t.is_alive():
                t.join(timeout=0.2)
    except BaseException as exc:  # Ctrl-C in the main thread: stop every group, then re-raise
        owner._stop_all(exc)
        for t in threads:
            t.join()
        raise
    finally:
        with owner._cond:
            owner._lockstep, owner._pending = False, {}
    if errors:
        raise next(iter(errors.values()))
    return dict(models)
