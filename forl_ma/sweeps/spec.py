"""Sweep specs: a TOML file (or dict) expanded into trials, each with a stable id.

A spec names a base run, the axes to vary and how the trained policy is scored::

    name = "ll_kappa"
    search = "grid"                 # or "random" (then `samples` and `random_seed`)
    checkpoint_every = 10000        # steps between a trial's checkpoints

    [base]                          # one run: the sweep vocabulary below, or dotted RunConfig keys
    env = "lunarlander_v0"
    method = "rc"
    timesteps = 200000
    horizon = 5

    [grid]                          # every combination (random search: each axis is sampled)
    kappa = [0.02, 0.05, 0.1]
    seed = [0, 1, 2]
    "algo.kwargs.learning_rate" = [3e-4]

    [random]                        # search = "random": {choice = [...]}, {uniform = [lo, hi]},
    lam = {log_uniform = [0.01, 1.0]}   # {log_uniform = [lo, hi]}, {int = [lo, hi]} (inclusive)

    [evaluation]                    # the score: evaluate_policy on the trained policy
    episodes = 10
    seed = 10000

The sweep vocabulary (:data:`FIELDS`) is the flat one of ``forl-ma train`` (``method``, ``env``,
``horizon`` or ``L``, ``kappa``, ``beta``, ``lam``, ``seed``, ``n_envs``, ``algo_kwargs`` ...),
built with :meth:`~forl_ma.runs.config.RunConfig.for_method`, so a method's own defaults
apply (κ = 0 for ``lc``). Any other :class:`~forl_ma.runs.config.RunConfig` field is set with a
dotted key into the ``config.json`` layout (``"env.kwargs.reward_scale"``,
``"algo.kwargs.learning_rate"``), applied afterwards and validated by
:meth:`~forl_ma.runs.config.RunConfig.from_dict`. A value a method does not take (κ for
``ppo`` and ``lc``, λ for ``ppo`` and ``rc``, any forecast option for ``ppo``) is dropped from
that trial, and trials that become equal are run once.

A trial's id is the first 12 hex digits of the SHA-256 of its resolved ``config.json`` and
its evaluation settings (canonical JSON), so the same trial has the same id in every sweep and
after any reordering of the spec.
"""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import itertools
import json
import math
import random
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from forl_ma.envs.spec import EnvSpec
from forl_ma.runs.config import AlgoSpec, ConfigError, RunConfig
from forl_ma.runs.training import CHECKPOINT_EVERY

if sys.version_info >= (3, 11):
    import tomllib
else:  # Python 3.10: the same parser as a package
    import tomli as tomllib

__all__ = [
    "FIELDS",
    "SweepError",
    "SweepSpec",
    "Trial",
    "expand",
    "load_sweep_spec",
    "trial_config",
    "trial_id",
]

_FORECAST = ("horizon", "kappa", "beta", "feedback")
_LOSS = ("lam", "entropy_heads")
_ALGO = ("algo", "n_envs", "subprocess", "seed", "net_arch", "torch_threads")
_ENV = ("env", "env_kwargs", "glosa")
#: the flat names a sweep may set (besides dotted ``config.json`` keys); ``L`` means ``horizon``
FIELDS = ("method", "timesteps", "algo_kwargs", *_ENV, *_FORECAST, *_LOSS, *_ALGO)
_ALIASES = {"L": "horizon"}
#: forecast / loss options each method does not take (dropped from its trials)
_NOT_TAKEN = {"ppo": (*_FORECAST, *_LOSS), "lc": ("kappa",), "rc": ("lam",)}
_DISTRIBUTIONS = ("choice", "uniform", "log_uniform", "int")
_TOP_KEYS = {"name", "search", "samples", "random_seed", "checkpoint_every", "base", "grid", "random", "evaluation"}


class SweepError(ValueError):
    """A sweep spec that is not valid; the message names the key."""


@dataclass(frozen=True)
class Trial:
    """One run of a sweep.

    Attributes:
        id: stable id (:func:`trial_id`).
        params: the swept values of this trial (axis name → value), for tables and plots.
        config: the resolved run config.
        evaluation: ``evaluate_policy`` options (``episodes``, ``seed``, ``deterministic``).
    """

    id: str
    params: Mapping[str, Any]
    config: RunConfig
    evaluation: Mapping[str, Any]

    @property
    def label(self) -> str:
        """``kappa=0.05 seed=1`` (the swept values)."""
        return " ".join(f"{k}={v}" for k, v in self.params.items()) or "base"

    def to_dict(self) -> dict[str, Any]:
        return {
            "id": self.id,
            "params": dict(self.params),
            "config": self.config.to_dict(),
            "evaluation": dict(self.evaluation),
        }


@dataclass(frozen=True)
class SweepSpec:
    """A parsed sweep spec (see the module docstring for the file format).

    Attributes:
        name: the sweep's name (default: the spec file's stem).
        base: the values every trial shares.
        grid: axis → list of values (grid search), or axis → distribution (random search).
        search: ``grid`` or ``random``.
        samples: random search: how many trials to draw.
        random_seed: random search: seed of the draws.
        evaluation: ``episodes`` (≥ 1), ``seed``, ``deterministic`` of the final evaluation.
        checkpoint_every: steps between a trial's checkpoints.
    """

    name: str = "sweep"
    base: Mapping[str, Any] = field(default_factory=dict)
    grid: Mapping[str, Any] = field(default_factory=dict)
    search: str = "grid"
    samples: int = 1
    random_seed: int = 0
    evaluation: Mapping[str, Any] = field(default_factory=dict)
    checkpoint_every: int = CHECKPOINT_EVERY

    def __post_init__(self) -> None:
        if self.search not in ("grid", "random"):
            raise SweepError(f"search must be 'grid' or 'random', got {self.search!r}")
        if not isinstance(self.samples, int) or self.samples < 1:
            raise SweepError(f"samples must be an integer ≥ 1, got {self.samples!r}")
        if not isinstance(self.checkpoint_every, int) or self.checkpoint_every < 1:
            raise SweepError(f"checkpoint_every must be an integer ≥ 1, got {self.checkpoint_every!r}")
        for key in (*self.base, *self.grid):
            _check_key(key)
        for key, values in self.grid.items():
            if self.search == "grid":
                if not isinstance(values, list) or not values:
                    raise SweepError(f"grid.{key} must be a non-empty list of values, got {values!r}")
            else:
                _check_distribution(key, values)
        evaluation = {"episodes": 10, "seed": 10_000, "deterministic": True, **self.evaluation}
        unknown = sorted(set(evaluation) - {"episodes", "seed", "deterministic"})
        if unknown:
            raise SweepError(f"evaluation: unknown keys {unknown}; known: episodes, seed, deterministic")
        if not isinstance(evaluation["episodes"], int) or evaluation["episodes"] < 1:
            raise SweepError(f"evaluation.episodes must be an integer ≥ 1, got {evaluation['episodes']!r}")
        object.__setattr__(self, "evaluation", evaluation)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], name: str = "sweep") -> SweepSpec:
        """Build a spec from the parsed TOML (or an equivalent dict).

        Raises:
            SweepError: unknown top-level keys, a grid and a random section together, bad values.
        """
        unknown = sorted(set(data) - _TOP_KEYS)
        if unknown:
            raise SweepError(f"unknown keys {unknown}; known: {sorted(_TOP_KEYS)}")
        search = data.get("search", "random" if "random" in data else "grid")
        if "grid" in data and "random" in data:
            raise SweepError("give either [grid] or [random], not both")
        axes = data.get("random" if search == "random" else "grid", {})
        for section in ("base", "grid", "random", "evaluation"):
            if section in data and not isinstance(data[section], Mapping):
                raise SweepError(f"[{section}] must be a table, got {data[section]!r}")
        return cls(
            name=str(data.get("name", name)),
            base=dict(data.get("base", {})),
            grid=dict(axes),
            search=search,
            samples=data.get("samples", 1),
            random_seed=data.get("random_seed", 0),
            evaluation=dict(data.get("evaluation", {})),
            checkpoint_every=data.get("checkpoint_every", CHECKPOINT_EVERY),
        )

    def to_dict(self) -> dict[str, Any]:
        out = dataclasses.asdict(self)
        out["random" if self.search == "random" else "grid"] = out.pop("grid")
        return out


def load_sweep_spec(path: str | Path) -> SweepSpec:
    """Read a sweep spec: TOML (``.toml``) or JSON (``.json``).

    Raises:
        FileNotFoundError: no such file. SweepError: not valid TOML/JSON or not a valid spec.
    """
    path = Path(path)
    text = path.read_text()
    try:
        data = json.loads(text) if path.suffix == ".json" else tomllib.loads(text)
    except (tomllib.TOMLDecodeError, json.JSONDecodeError) as exc:
        raise SweepError(f"{path}: not valid {'JSON' if path.suffix == '.json' else 'TOML'}: {exc}") from None
    try:
        return SweepSpec.from_dict(data, name=path.stem)
    except (SweepError, ConfigError) as exc:
        raise SweepError(f"{path}: {exc}") from None


def expand(spec: SweepSpec) -> list[Trial]:
    """The trials of ``spec``, in spec order (grid: the last axis varies fastest), duplicates
    (trials equal after dropping what their method does not take) removed.

    Raises:
        SweepError: a combination that is not a valid run config (naming its values).
    """
    if spec.search == "grid":
        names = list(spec.grid)
        points = [dict(zip(names, combo)) for combo in itertools.product(*(spec.grid[n] for n in names))]
    else:
        rng = random.Random(spec.random_seed)
        points = [{k: _draw(rng, d) for k, d in spec.grid.items()} for _ in range(spec.samples)]
    trials: dict[str, Trial] = {}
    for point in points:
        try:
            config, used = trial_config({**spec.base, **point})
        except (ConfigError, TypeError, ValueError) as exc:
            raise SweepError(f"trial {point}: {exc}") from None
        params = {k: v for k, v in point.items() if k in used}
        tid = trial_id(config, spec.evaluation)
        trials.setdefault(tid, Trial(tid, params, config, dict(spec.evaluation)))
    return list(trials.values())


def trial_config(values: Mapping[str, Any]) -> tuple[RunConfig, set[str]]:
    """The resolved :class:`RunConfig` of one trial's flat and dotted ``values``.

    Returns:
        ``(config, used)``: the config and the keys of ``values`` it took (the others are
        options its method does not take).
    Raises:
        ConfigError: a value the config rejects.
    """
    values = {_ALIASES.get(k, k): v for k, v in values.items()}
    method = values.get("method", RunConfig.method)
    dropped = {k for k in values if k in _NOT_TAKEN.get(method, ())}
    flat = {k: v for k, v in values.items() if "." not in k and k not in dropped}
    dotted = {k: v for k, v in values.items() if "." in k}
    env = EnvSpec(flat.get("env", "lunarlander_v0"), kwargs=flat.get("env_kwargs") or {}, glosa=flat.get("glosa"))
    forecast = {k: flat[k] for k in _FORECAST if k in flat}
    loss = {k: flat[k] for k in _LOSS if k in flat}
    algo = AlgoSpec(kwargs=flat.get("algo_kwargs") or {}, **{k: flat[k] for k in _ALGO if k in flat})
    extra = {"timesteps": flat["timesteps"]} if "timesteps" in flat else {}
    config = RunConfig.for_method(
        method, env, forecast=forecast or None, loss=loss or None, algo=algo, **extra
    ).resolved()
    if dotted:
        data = config.to_dict()
        for key, value in dotted.items():
            _set_dotted(data, key, value)
        config = RunConfig.from_dict(data, source="sweep").resolved()
    return config, set(_ALIASES.get(k, k) for k in values) - dropped


def trial_id(config: RunConfig, evaluation: Mapping[str, Any]) -> str:
    """12 hex digits of the SHA-256 of the canonical JSON of ``config`` (resolved) and ``evaluation``."""
    text = json.dumps({"config": config.resolved().to_dict(), "evaluation": dict(evaluation)}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def _check_key(key: str) -> None:
    if "." in key:
        return
    if _ALIASES.get(key, key) not in FIELDS:
        raise SweepError(f"unknown sweep field {key!r}; known: {sorted(FIELDS)} or a dotted config.json key")


def _check_distribution(key: str, dist: Any) -> None:
    if not isinstance(dist, Mapping) or len(dist) != 1 or next(iter(dist)) not in _DISTRIBUTIONS:
        raise SweepError(f"random.{key} must be one of {{{' | '.join(_DISTRIBUTIONS)} = [...]}}, got {dist!r}")
    kind, args = next(iter(dist.items()))
    if not isinstance(args, list) or not args:
        raise SweepError(f"random.{key}.{kind} needs a list, got {args!r}")
    if kind != "choice":
        if len(args) != 2 or not all(isinstance(a, (int, float)) for a in args) or args[0] > args[1]:
            raise SweepError(f"random.{key}.{kind} needs [low, high] with low ≤ high, got {args!r}")
        if kind == "log_uniform" and args[0] <= 0:
            raise SweepError(f"random.{key}.log_uniform needs low > 0, got {args!r}")
        if kind == "int" and not all(isinstance(a, int) for a in args):
            raise SweepError(f"random.{key}.int needs integer bounds, got {args!r}")


def _draw(rng: random.Random, dist: Mapping[str, Any]) -> Any:
    kind, args = next(iter(dist.items()))
    if kind == "choice":
        return copy.deepcopy(rng.choice(args))
    if kind == "int":
        return rng.randint(args[0], args[1])
    if kind == "uniform":
        return rng.uniform(args[0], args[1])
    return math.exp(rng.uniform(math.log(args[0]), math.log(args[1])))


def _set_dotted(data: dict, key: str, value: Any) -> None:
    """``data["a"]["b"]["c"] = value`` for ``key = "a.b.c"`` (missing tables are created)."""
    *path, last = key.split(".")
    node = data
    for i, part in enumerate(path):
        child = node.get(part)
        if child is None:
            child = node[part] = {}
        if not isinstance(child, dict):
            raise ConfigError(f"{'.'.join(path[: i + 1])} is not a table (cannot set {key})")
        node = child
    node[last] = copy.deepcopy(value)
