"""Mixed teams and groups in a run: which agents train in which group, which act as partners.

A :class:`~forl_ma.runs.config.RunConfig` names partners (``partners``: agent or group →
partner spec string) and groups (``groups``); :func:`plan_team` checks them against the env and
returns a :class:`TeamPlan`. A plan with one trained group trains on one
:class:`~forl_ma.agents.vec_env.ParallelVecEnv` (the partners act inside it); with several groups
:func:`train_team_in` trains one model per group on a
:class:`~forl_ma.agents.groups.GroupedVecEnv` with :func:`~forl_ma.agents.groups.learn_groups`.

Run folder of a team run: ``grouping.json`` (``{"groups": {group: [agents]}, "partners": {agent:
spec string}, "descriptions": {agent: description}}``); with several groups each group's model
lives in ``groups/<group>/`` (``checkpoints/`` in the safetensors format, ``model.zip``,
``metrics.csv``). :func:`load_team` rebuilds them; a :class:`Team` is the ``{agent: policy}``
mapping that evaluation and probes step the env with, partners included.

Partner spec strings (:func:`partner_from_string`): ``"random"``; a run folder path; an SB3
``.zip`` path (read by unpickling it: only files you made; a run folder's config naming one is
refused by :func:`~forl_ma.runs.training.read_run_config` without ``trust_pickle``);
``"module:name"``, where ``name`` is a :class:`~forl_ma.agents.partners.FromEnv` or a class (built
as ``name(env, agent)`` in the env's process), or a callable ``(obs, info) -> action`` / an object
with ``act(obs, info)`` (a scripted policy).
"""

from __future__ import annotations

import dataclasses
import importlib
import json
import os
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import CallbackList

from forl_ma.agents.env_runner import EnvRunner
from forl_ma.agents.groups import GroupedVecEnv, learn_groups
from forl_ma.agents.partners import (
    FromEnv,
    PartnerSpec,
    RunFolderPolicy,
    SB3ZipPolicy,
    describe_partner,
    resolve_partner,
)
from forl_ma.agents.vec_env import ParallelVecEnv
from forl_ma.agents.workers import WorkerPool
from forl_ma.envs.spec import build_env
from forl_ma.probes.policies import PolicyOutput, ProbePolicy
from forl_ma.runs.callbacks import ForecastMetricsCallback
from forl_ma.runs.checkpoint import capture, load_checkpoint, read_snapshot, restore
from forl_ma.runs.config import ConfigError, RunConfig
from forl_ma.runs.run_folder import CheckpointCallback, RunFolder, latest_checkpoint, signals_deferred
from forl_ma.utils import write_json_atomic

__all__ = [
    "GROUPING_FILE",
    "GROUPS_DIR",
    "Team",
    "TeamPlan",
    "partner_from_string",
    "plan_team",
    "team_vec_env",
    "train_team_in",
    "load_team",
    "is_team_run",
]

GROUPING_FILE = "grouping.json"
GROUPS_DIR = "groups"


def partner_from_string(spec: str) -> PartnerSpec:
    """The partner policy a spec string names (see the module docstring); picklable.

    Raises:
        ConfigError: a path that does not exist, a module that cannot be imported or lacks the name.
    """
    if spec == "random":
        return "random"
    if spec.endswith(".zip"):
        if not Path(spec).is_file():
            raise ConfigError(f"partner {spec!r}: no such SB3 .zip file")
        return SB3ZipPolicy(os.path.abspath(spec))
    if Path(spec).is_dir():
        if not (Path(spec) / "config.json").is_file():
            raise ConfigError(f"partner {spec!r} is a folder but not a run folder (no config.json)")
        return RunFolderPolicy(os.path.abspath(spec))
    module_name, sep, attr = spec.partition(":")
    if not sep or not module_name or not attr:
        raise ConfigError(
            f"partner {spec!r} is not 'random', an existing run folder or .zip file, or 'module:callable'"
        )
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise ConfigError(f"partner {spec!r}: cannot import {module_name!r} ({exc})") from None
    if not hasattr(module, attr):
        raise ConfigError(f"partner {spec!r}: module {module_name!r} has no {attr!r}")
    obj = getattr(module, attr)
    if isinstance(obj, type):  # a class: built as cls(env, agent) where the env lives
        return FromEnv(obj)
    return obj


@dataclass(frozen=True)
class TeamPlan:
    """Who trains and who acts as a partner, checked against the env.

    Attributes:
        groups: ``{group: [agents]}`` of trained agents (each group shares spaces).
        partners: ``{agent: spec string}`` (group keys expanded to their agents).
    """

    groups: dict[str, list[str]]
    partners: dict[str, str]

    @property
    def grouped(self) -> bool:
        """True when more than one group trains (one model per group)."""
        return len(self.groups) > 1

    @property
    def is_default(self) -> bool:
        """True for today's single shared policy over every agent, no partners."""
        return not self.partners and list(self.groups) == ["agents"]

    def resolved_partners(self) -> dict[str, PartnerSpec]:
        """``{agent: partner policy}`` as the vec envs take them."""
        return {a: partner_from_string(s) for a, s in self.partners.items()}

    def to_dict(self) -> dict:
        return {
            "groups": {g: list(m) for g, m in self.groups.items()},
            "partners": dict(self.partners),
            "descriptions": {a: describe_partner(p) for a, p in self.resolved_partners().items()},
        }


def _auto_groups(config: RunConfig) -> dict[str, list[str]]:
    """Every agent of the built env grouped by spaces (in a worker process when the env needs one)."""
    make = _EnvFactory(config)
    if config.algo.subprocess:
        pool = WorkerPool([make], {"groups": "auto", "partners": {}}, subprocess=True)
        try:
            return pool.call("describe")[0]["groups"]
        finally:
            pool.close()
    runner = EnvRunner(make, groups="auto")
    try:
        return runner.describe()["groups"]
    finally:
        runner.close()


@dataclass(frozen=True)
class _EnvFactory:
    """Picklable ``build_env(config.env)``."""

    config: RunConfig

    def __call__(self):
        return build_env(self.config.env)


def plan_team(config: RunConfig) -> TeamPlan:
    """Check ``config.partners`` / ``config.groups`` against the env and decide the groups.

    Partner keys are agents, groups of ``config.groups`` or the automatic groups of all agents
    (e.g. ``"evader"``). Without ``groups`` the trained agents form one group ``"agents"`` when
    they share spaces, else one group per kind of spaces (as ``"auto"``).

    Raises:
        ConfigError: an unknown agent or group, an agent given two partners, an agent both a
            partner and a FoRL agent (``env.agents``) or in a trained group, a group whose agents'
            spaces differ, an agent neither trained nor a partner.
    """
    config = config.resolved()
    by_space = _auto_groups(config)  # every agent, by identical (obs, action) spaces
    possible = [a for members in by_space.values() for a in members]
    kind_of = {a: g for g, members in by_space.items() for a in members}
    declared = dict(config.groups) if isinstance(config.groups, Mapping) else {}
    partners: dict[str, str] = {}
    for key, spec in (config.partners or {}).items():
        if key in possible:
            members = [key]
        elif key in declared:
            members = list(declared.pop(key))
        elif key in by_space:
            members = list(by_space[key])
        else:
            raise ConfigError(
                f"partners: {key!r} is neither an agent ({possible}) nor a group ({sorted({*by_space, *declared})})"
            )
        for a in members:
            if a in partners:
                raise ConfigError(f"partners: agent {a!r} is given two partner policies")
            partners[a] = spec
    forl_agents = set(config.env.agents or ()) if config.env.forecast is not None else set()
    both = sorted(forl_agents & set(partners))
    if both:
        raise ConfigError(f"agents {both} are chosen FoRL agents (--forl-agents) and also given a partner; choose one")
    free = [a for a in possible if a not in partners]
    if declared:
        seen = set()
        for g, members in declared.items():
            for a in members:
                if a not in possible:
                    raise ConfigError(f"groups.{g}: {a!r} is not an agent of the env ({possible})")
                if a in partners:
                    raise ConfigError(f"agent {a!r} is in trained group {g!r} and also given a partner; choose one")
            kinds = {kind_of[a] for a in members}
            if len(kinds) > 1:
                raise ConfigError(
                    f"groups.{g} mixes agents of different observation/action spaces "
                    f"({ {k: [a for a in members if kind_of[a] == k] for k in kinds} }); one policy per group needs "
                    "identical spaces (use groups 'auto')"
                )
            seen.update(members)
        idle = [a for a in free if a not in seen]
        if idle:
            raise ConfigError(f"agents {idle} are neither in a trained group nor given a partner")
        groups = {g: list(m) for g, m in declared.items()}
    else:
        if not free:
            raise ConfigError("every agent is given a partner: nothing is left to train")
        groups = {}
        for g, members in by_space.items():
            kept = [a for a in members if a not in partners]
            if kept:
                groups[g] = kept
        if config.groups is None and len(groups) == 1:
            groups = {"agents": free}
    for spec in set(partners.values()):
        partner_from_string(spec)  # a spec that names nothing fails here, not in a worker
    return TeamPlan(groups, partners)


def team_vec_env(config: RunConfig, plan: TeamPlan):
    """The vec env of a plan: a :class:`ParallelVecEnv` for one group, else a :class:`GroupedVecEnv`."""
    make = _EnvFactory(config)
    copies = [make] * int(config.algo.n_envs or 1)
    if plan.grouped:
        return GroupedVecEnv(
            copies, groups=plan.groups, partners=plan.resolved_partners(), subprocess=bool(config.algo.subprocess)
        )
    (members,) = plan.groups.values()
    return ParallelVecEnv(
        copies, subprocess=bool(config.algo.subprocess), agents=members, partners=plan.resolved_partners()
    )


def write_grouping(run_dir: Path, plan: TeamPlan) -> None:
    """``grouping.json``: the groups, the partner spec strings and their descriptions."""
    write_json_atomic(Path(run_dir) / GROUPING_FILE, plan.to_dict())


def is_team_run(run_dir: str | Path) -> bool:
    return (Path(run_dir) / GROUPING_FILE).is_file()


def read_grouping(run_dir: str | Path) -> TeamPlan:
    data = json.loads((Path(run_dir) / GROUPING_FILE).read_text())
    if not isinstance(data, dict) or not isinstance(data.get("groups"), dict):
        raise ValueError(f"{Path(run_dir) / GROUPING_FILE} is not a grouping file")
    return TeamPlan({g: list(m) for g, m in data["groups"].items()}, dict(data.get("partners") or {}))


class Team(Mapping[str, Any]):
    """A trained team: ``{group: model}`` plus the partners, as ``{agent: policy}``.

    Iterating gives the trained agents; :meth:`policies` adds the partners, resolved against an
    env (partners need the agent's spaces), which is what evaluation and probes step with.

    Attributes:
        models: ``{group: SB3 model}``. plan: the :class:`TeamPlan`.
    """

    def __init__(self, models: Mapping[str, Any], plan: TeamPlan):
        self.models = dict(models)
        self.plan = plan
        self._agent_group = {a: g for g, members in plan.groups.items() for a in members}

    def __getitem__(self, agent: str) -> Any:
        return self.models[self._agent_group[agent]]

    def __iter__(self) -> Iterator[str]:
        return iter(self._agent_group)

    def __len__(self) -> int:
        return len(self._agent_group)

    def single(self):
        """The one model of a one-group team."""
        if len(self.models) != 1:
            raise ValueError(f"the team has {len(self.models)} groups ({sorted(self.models)}), not one model")
        return next(iter(self.models.values()))

    def policies(self, env) -> dict[str, Any]:
        """``{agent: policy}`` for every agent of ``env``: the group models and the partners
        (resolved against ``env``'s spaces) as scripted controllers."""
        out: dict[str, Any] = {a: self[a] for a in self}
        for a, spec in self.plan.partners.items():
            partner = resolve_partner(partner_from_string(spec), a, env.observation_space(a), env.action_space(a), env)
            if hasattr(partner, "seed"):
                partner.seed(0, list(env.possible_agents).index(a))
            out[a] = PartnerPolicy(partner, name=f"partner:{spec}")
        return out


class PartnerPolicy(ProbePolicy):
    """A resolved partner (``act(obs, info)``, one agent) as a probe/rollout policy; not Markov
    in general (scripted partners may read the info), so WMU and Q skip it."""

    markov = False
    non_markov_reason = "a partner policy acting on (observation, info)"

    def __init__(self, partner, name: str | None = None):
        self.partner = partner
        self.name = name or type(partner).__name__

    def reset(self, seed: int | None = None) -> None:
        if hasattr(self.partner, "reset"):
            self.partner.reset()

    def act(self, obs: np.ndarray, infos: list[dict] | None = None) -> PolicyOutput:
        infos = infos if infos is not None else [{} for _ in range(len(obs))]
        return PolicyOutput(actions=np.stack([np.asarray(self.partner.act(o, i)) for o, i in zip(obs, infos)]))


# ------------------------------------------------------------------------------ training


def _group_dir(run_dir: Path, group: str) -> Path:
    return Path(run_dir) / GROUPS_DIR / group


def train_team_in(
    folder: RunFolder,
    config: RunConfig,
    plan: TeamPlan,
    build_model: Callable[..., Any],
    save_model: Callable[[Any, Path], Any],
    progress_bar: bool,
    print_every_s: float | None,
    model: Team | None,
    every: int,
) -> str:
    """Train one model per group of ``plan`` in ``folder`` (the grouped branch of ``train``).

    Each group gets ``groups/<group>/``: metrics, periodic checkpoints (at its rollout
    boundaries, which all groups share) and ``model.zip``. Group k's model is seeded with
    ``seed + k``. Resuming restores each group's model, optimizer and counters; the global RNG
    states are shared by the groups' threads, so a resumed grouped run is not bit-identical to
    an uninterrupted one.

    Returns:
        the final state: ``"completed"`` or ``"interrupted"``.
    """
    run_dir = folder.path
    write_grouping(run_dir, plan)
    genv = team_vec_env(config, plan)
    try:
        genv.seed(config.algo.seed)
        resumed = {}
        models: dict[str, Any] = {}
        for k, g in enumerate(plan.groups):
            venv = genv.vec_envs[g]
            latest = latest_checkpoint(_group_dir(run_dir, g)) if folder.mode == "resume" else None
            group_config = dataclasses.replace(config, algo=dataclasses.replace(config.algo, seed=config.algo.seed + k))
            if latest is not None:
                resumed[g] = read_snapshot(latest)
                models[g] = load_checkpoint(
                    latest,
                    lambda env, c=group_config, g=g: build_model(
                        c, env, tensorboard_log=str(_group_dir(run_dir, g) / "tb")
                    ),
                )
                models[g].set_env(venv)
            elif model is not None:
                models[g] = model.models[g]
                models[g].set_env(venv)
            else:
                models[g] = build_model(group_config, venv, tensorboard_log=str(_group_dir(run_dir, g) / "tb"))
        steps0 = sum(m.num_timesteps for m in models.values())
        first = next(iter(resumed.values()), None)
        target = (
            int(first.state["extra"].get("target_timesteps", steps0 + config.timesteps))
            if first is not None
            else steps0 + config.timesteps
        )
        folder.update(target_timesteps=target, timesteps=steps0)
        metrics = {
            g: ForecastMetricsCallback(_group_dir(run_dir, g), None if progress_bar else print_every_s, target)
            for g in plan.groups
        }
        ckpts = {}
        for g in plan.groups:
            if g in resumed:
                metrics[g].continue_from(resumed[g].state["extra"].get("metrics_rows", []))
            ckpts[g] = CheckpointCallback(
                folder, every, metrics[g], {"target_timesteps": target}, resumed.get(g), under=_group_dir(run_dir, g)
            )
        state = "running"
        try:
            if target > steps0:
                learn_groups(
                    models,
                    target - steps0,
                    callbacks={g: CallbackList([metrics[g], ckpts[g]]) for g in plan.groups},
                    tb_log_name="run",
                    reset_num_timesteps=steps0 == 0,
                )
            state = "completed"
        except KeyboardInterrupt:
            state = "interrupted"
        with signals_deferred():
            for g, m in models.items():
                if state == "interrupted" and ckpts[g].last is not None:
                    snapshot = ckpts[g].last
                    restore(m, snapshot)
                else:
                    snapshot = capture(m, {"target_timesteps": target, "metrics_rows": list(metrics[g].rows)})
                folder.save(snapshot, final=state == "completed", under=_group_dir(run_dir, g))
                save_model(m, _group_dir(run_dir, g) / "model.zip")
        folder.update(timesteps=int(sum(m.num_timesteps for m in models.values())))
        return state
    finally:
        genv.close()


def load_team(run_dir: str | Path, config: RunConfig, build_model: Callable[..., Any], device: str = "cpu") -> Team:
    """Rebuild a team run's models from ``groups/<group>/checkpoints`` (safetensors, no
    unpickling) or, for a one-group team, from the run's own checkpoint.

    Raises:
        FileNotFoundError: a group without a checkpoint.
    """
    run_dir = Path(run_dir)
    plan = read_grouping(run_dir)
    models = {}
    if not plan.grouped:
        (g,) = plan.groups
        latest = latest_checkpoint(run_dir)
        if latest is None:
            raise FileNotFoundError(f"{run_dir} has no checkpoint (checkpoints/latest.json)")
        models[g] = load_checkpoint(latest, lambda env: build_model(config, env))
    else:
        for k, g in enumerate(plan.groups):
            latest = latest_checkpoint(_group_dir(run_dir, g))
            if latest is None:
                raise FileNotFoundError(f"{run_dir}: group {g!r} has no checkpoint ({_group_dir(run_dir, g)})")
            c = dataclasses.replace(config, algo=dataclasses.replace(config.algo, seed=config.algo.seed + k))
            models[g] = load_checkpoint(latest, lambda env, c=c: build_model(c, env))
    for m in models.values():
        m.policy.to(device)
    return Team(models, plan)
