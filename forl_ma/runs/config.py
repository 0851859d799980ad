"""The run config: frozen, validated, nested — the single source of truth of a training run.

:class:`RunConfig` holds the :class:`~forl_ma.envs.spec.EnvSpec` (whose ``forecast`` is the
FoRL :class:`~forl_ma.forl.spec.ForecastSpec`: L, κ, β, feedback), the learner's
:class:`~forl_ma.forl.spec.LossConditioningSpec` (λ, entropy heads), the :class:`AlgoSpec`
(SB3 algorithm, its keyword options, network, env copies, seed, threads), the method and the
step budget. It travels intact from the command line (``forl-ma train``, whose flags are
generated from these fields) to the env builder, the FoRL wrapper and the trainer, and is
written as the run folder's ``config.json`` (:meth:`RunConfig.to_dict`, read back by
:func:`load_config`, which validates every key and type).

Methods (paper section 4): ``ppo`` (SB3's PPO/A2C on the raw env: no forecast spec, no loss
spec), ``rc`` (κ > 0 through the FoRL wrapper, λ = 0), ``lc`` (κ = 0, λ > 0), ``rc+lc`` (both).
Baselines (:mod:`forl_ma.baselines`): ``fao`` (FoRL with ``feedback=False``, Table 3),
``exforl`` (FoRL's wrapper with forecasts from a separate network, λ > 0 trains it, κ is its
α), ``terl`` (PPO with TERL's reward, :attr:`RunConfig.terl` holds α) and ``chunking``
(open-loop chunks of L actions: ``env.chunk = L``, no forecast or loss spec).
A config whose specs contradict its method is an error, never silently changed: a κ given with
``lc`` (or a λ with ``rc``) would otherwise train something other than what the command line
says, and a figure made from it would be wrong. :meth:`RunConfig.for_method` fills unset specs
with the method's own values (``lc``: κ = 0; ``rc``: λ = 0).

Per-env defaults (:data:`ENV_DEFAULTS`: env copies, worker processes, env and SB3 options)
are applied by :meth:`RunConfig.resolved`, which returns a new config; :func:`train` saves
the resolved one, so a run folder states every value it used.
"""

from __future__ import annotations

import dataclasses
import inspect
import json
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from stable_baselines3 import A2C, PPO

from forl_ma.baselines.spec import TERLSpec
from forl_ma.envs.spec import EnvSpec
from forl_ma.forl.spec import ForecastSpec, LossConditioningSpec
from forl_ma.utils.validation import require_finite

__all__ = [
    "METHODS",
    "FORL_METHODS",
    "ALGOS",
    "ENV_DEFAULTS",
    "AlgoSpec",
    "RunConfig",
    "ConfigError",
    "load_config",
    "spec_from_dict",
    "FINETUNE_OVERRIDES",
]

METHODS = ("ppo", "rc", "lc", "rc+lc", "fao", "exforl", "terl", "chunking")
#: methods that train through the FoRL wrapper with FoRLPPO / FoRLA2C
FORL_METHODS = ("rc", "lc", "rc+lc", "fao", "exforl")
ALGOS = ("ppo", "a2c")
#: the format version written into ``config.json`` (files without one are the flat format
#: of forl-ma ≤ 0.1 and are converted on reading)
CONFIG_VERSION = 2
#: what ``finetune`` may change (the model's spaces do not depend on them)
FINETUNE_OVERRIDES = ("kappa", "beta", "lam", "entropy_heads")

#: Per-env defaults (RL Zoo's tuned PPO settings for LunarLander; paper: 256-256 MLP, 8 envs).
ENV_DEFAULTS: dict[str, dict[str, Any]] = {
    "lunarlander_v0": dict(
        n_envs=8,
        algo_kwargs=dict(n_steps=1024, batch_size=64, n_epochs=4, gamma=0.999, gae_lambda=0.98, ent_coef=0.01),
    ),
    # SUMO envs: one worker process per simulation (libsumo holds one per process); the reward
    # (≈ −50 per 3 s decision at moderate demand) is scaled by 0.01 for the value function.
    **{
        name: dict(
            n_envs=2,
            subprocess=True,
            env_kwargs=dict(reward_scale=0.01),
            algo_kwargs=dict(n_steps=256, batch_size=128, n_epochs=10, gamma=0.99, gae_lambda=0.95, ent_coef=0.01),
        )
        for name in ("intersection_v0", "arterial_v0", "grid_v0", "tsc_v0")
    },
    "highway_v0": dict(
        n_envs=8,
        algo_kwargs=dict(n_steps=256, batch_size=64, n_epochs=10, gamma=0.9, gae_lambda=0.95, learning_rate=5e-4),
    ),
}
#: env copies when the env has no default
DEFAULT_N_ENVS = 8

#: SB3 constructor options set by the trainer itself (not accepted in ``AlgoSpec.kwargs``)
_RESERVED_KWARGS = {"policy", "env", "seed", "policy_kwargs", "tensorboard_log", "_init_setup_model"}
_POSITIVE_INT_KWARGS = ("n_steps", "batch_size", "n_epochs")


class ConfigError(ValueError):
    """A run config (or its ``config.json``) that is not valid; the message names the field."""


def _sb3_options(algo: str) -> set[str]:
    cls = PPO if algo == "ppo" else A2C
    return set(inspect.signature(cls.__init__).parameters) - {"self"} - _RESERVED_KWARGS


@dataclass(frozen=True)
class AlgoSpec:
    """The learner: which SB3 algorithm, its options and how it runs.

    Attributes:
        algo: ``ppo`` or ``a2c`` (SB3's for method ppo, FoRLPPO/FoRLA2C otherwise).
        kwargs: SB3 hyperparameters (``n_steps``, ``batch_size``, ``gamma``, ...); the env's
            defaults fill the ones not given.
        net_arch: hidden layer sizes of the policy and value MLPs.
        n_envs: parallel env copies (each agent of each copy is one policy slot); None: the
            env's default (8; SUMO envs 2).
        subprocess: one worker process per env copy; None: the env's default (on for SUMO
            envs, which libsumo needs).
        seed: seed ≥ 0 of the env copies (copy i resets with seed + i), action sampling and
            network initialisation.
        torch_threads: torch CPU threads ≥ 1.
    """

    algo: str = "ppo"
    kwargs: Mapping[str, Any] = field(default_factory=dict)
    net_arch: tuple[int, ...] = (256, 256)
    n_envs: int | None = None
    subprocess: bool | None = None
    seed: int = 0
    torch_threads: int = 1

    def __post_init__(self) -> None:
        if self.algo not in ALGOS:
            raise ConfigError(f"algo must be one of {ALGOS}, got {self.algo!r}")
        if not isinstance(self.kwargs, Mapping):
            raise ConfigError(f"algo_kwargs must be a JSON object, got {self.kwargs!r}")
        kwargs = dict(require_finite("algo_kwargs", self.kwargs))
        unknown = sorted(set(kwargs) - _sb3_options(self.algo))
        if unknown:
            raise ConfigError(
                f"algo_kwargs: unknown {self.algo.upper()} options {unknown}; known: {sorted(_sb3_options(self.algo))}"
            )
        for key in _POSITIVE_INT_KWARGS:
            if key in kwargs and (not _is_int(kwargs[key]) or kwargs[key] < 1):
                raise ConfigError(f"algo_kwargs.{key} must be an integer ≥ 1, got {kwargs[key]!r}")
        object.__setattr__(self, "kwargs", kwargs)
        arch = self.net_arch
        if isinstance(arch, (str, bytes)) or not all(_is_int(n) and n >= 1 for n in arch):
            raise ConfigError(f"net_arch must be a list of layer sizes ≥ 1, got {arch!r}")
        object.__setattr__(self, "net_arch", tuple(arch))
        if self.n_envs is not None and (not _is_int(self.n_envs) or self.n_envs < 1):
            raise ConfigError(f"n_envs must be an integer ≥ 1, got {self.n_envs!r}")
        if self.subprocess is not None and not isinstance(self.subprocess, bool):
            raise ConfigError(f"subprocess must be true, false or null, got {self.subprocess!r}")
        if not _is_int(self.seed) or self.seed < 0:
            raise ConfigError(f"seed must be an integer ≥ 0, got {self.seed!r}")
        if not _is_int(self.torch_threads) or self.torch_threads < 1:
            raise ConfigError(f"torch_threads must be an integer ≥ 1, got {self.torch_threads!r}")


@dataclass(frozen=True)
class RunConfig:
    """Everything that defines a training run (saved as the run folder's ``config.json``).

    Attributes:
        env: the env and its wrappers (:class:`~forl_ma.envs.spec.EnvSpec`); its ``forecast``
            is the FoRL forecast spec (None for method ppo).
        method: one of :data:`METHODS` (must agree with the specs).
        loss: the forecast loss (:class:`~forl_ma.forl.spec.LossConditioningSpec`); None for
            method ppo.
        algo: the learner (:class:`AlgoSpec`).
        timesteps: env steps to train, > 0.
        init_from: run folder this run fine-tunes (None: trained from scratch).
        terl: TERL's α and predictor (:class:`~forl_ma.baselines.spec.TERLSpec`); method
            ``terl`` only.
        partners: agents (or groups of ``groups``) that act from a given policy instead of
            being trained: name → ``"random"``, ``"module:callable"`` (a scripted ``(obs, info)
            -> action``), ``"module:factory"`` (a :class:`~forl_ma.agents.partners.FromEnv`
            factory), a run folder or an SB3 ``.zip`` path (None: every agent trains).
        groups: one shared policy per group of agents with identical spaces: group → agents,
            or ``"auto"`` (group by spaces); None: one policy when the trained agents share
            spaces, else as ``"auto"``.
    """

    env: EnvSpec = field(default_factory=lambda: EnvSpec(forecast=ForecastSpec()))
    method: str = "rc+lc"
    loss: LossConditioningSpec | None = field(default_factory=LossConditioningSpec)
    algo: AlgoSpec = field(default_factory=AlgoSpec)
    timesteps: int = 1_000_000
    init_from: str | None = None
    terl: TERLSpec | None = None
    partners: Mapping[str, str] | None = None
    groups: Mapping[str, tuple[str, ...]] | str | None = None

    def __post_init__(self) -> None:
        _check_team_fields(self)
        if self.method not in METHODS:
            raise ConfigError(f"method must be one of {METHODS}, got {self.method!r}")
        for name, cls in (("env", EnvSpec), ("algo", AlgoSpec)):
            if not isinstance(getattr(self, name), cls):
                raise ConfigError(f"{name} must be a {cls.__name__}, got {type(getattr(self, name)).__name__}")
        if self.loss is not None and not isinstance(self.loss, LossConditioningSpec):
            raise ConfigError(f"loss must be a LossConditioningSpec or None, got {type(self.loss).__name__}")
        forecast, loss = self.env.forecast, self.loss
        self._check_baseline()
        if self.method in ("ppo", "terl", "chunking"):
            if forecast is not None or loss is not None:
                raise ConfigError(
                    f"method {self.method!r} trains without the FoRL wrapper: it takes no forecast options "
                    "(kappa, beta, feedback; chunking's L is env.chunk) and no loss options (lam, "
                    "entropy_heads); use a FoRL method"
                )
        else:
            if forecast is None or loss is None:
                raise ConfigError(f"method {self.method!r} needs a forecast spec (env.forecast) and a loss spec")
            if self.method == "lc" and forecast.kappa != 0:
                raise ConfigError(
                    f"method 'lc' trains with κ = 0, got kappa={forecast.kappa}; use method 'rc+lc' for both terms"
                )
            if self.method == "rc" and loss.lam != 0:
                raise ConfigError(
                    f"method 'rc' trains with λ = 0, got lam={loss.lam}; use method 'rc+lc' for both terms"
                )
            if self.method == "fao" and forecast.feedback:
                raise ConfigError("method 'fao' is FoRL without forecast feedback: it needs feedback=False")
            if self.method == "exforl" and (not forecast.feedback or loss.lam <= 0 or forecast.horizon < 2):
                raise ConfigError(
                    "method 'exforl' feeds its forecaster's predictions back (feedback=True), trains the "
                    f"forecaster with λ > 0 and needs L ≥ 2; got feedback={forecast.feedback}, "
                    f"lam={loss.lam}, horizon={forecast.horizon}"
                )
        if not _is_int(self.timesteps) or self.timesteps <= 0:
            raise ConfigError(f"timesteps must be an integer > 0, got {self.timesteps!r}")
        if self.init_from is not None and not isinstance(self.init_from, str):
            raise ConfigError(f"init_from must be a path or null, got {self.init_from!r}")

    def _check_baseline(self) -> None:
        """The baseline parts (``terl``, ``env.chunk``) agree with the method."""
        if self.terl is not None and not isinstance(self.terl, TERLSpec):
            raise ConfigError(f"terl must be a TERLSpec or None, got {type(self.terl).__name__}")
        if (self.method == "terl") != (self.terl is not None):
            raise ConfigError(
                "method 'terl' needs a TERL spec (terl=TERLSpec(alpha=...))"
                if self.method == "terl"
                else f"TERL options (alpha, predictor_*) are for method 'terl', not {self.method!r}"
            )
        if (self.method == "chunking") != (self.env.chunk is not None):
            raise ConfigError(
                "method 'chunking' needs env.chunk = L (the chunk length)"
                if self.method == "chunking"
                else f"env.chunk (open-loop chunks) is for method 'chunking', not {self.method!r}"
            )

    # ------------------------------------------------------------------ construction
    @classmethod
    def for_method(
        cls,
        method: str,
        env: EnvSpec,
        forecast: ForecastSpec | Mapping[str, Any] | None = None,
        loss: LossConditioningSpec | Mapping[str, Any] | None = None,
        **fields: Any,
    ) -> RunConfig:
        """A config for ``method`` on ``env`` (a spec without a forecast), filling what is not
        given with the method's own values.

        Args:
            method: one of :data:`METHODS`.
            env: the env spec; its ``forecast`` must be None (it is set from ``forecast``).
            forecast: a ForecastSpec or a dict of its fields (missing fields: the spec's
                defaults, except κ = 0 for ``lc``); must be None for ``ppo``.
            loss: a LossConditioningSpec or a dict of its fields (missing: the defaults, except
                λ = 0 for ``rc``); must be None for ``ppo``.
            fields: the other :class:`RunConfig` fields (``algo``, ``timesteps``, ``init_from``,
                ``terl``: a TERLSpec or a dict of its fields, filled with the defaults for ``terl``).

        Baselines: ``fao`` takes FoRL's fields with feedback off; ``exforl`` FoRL's fields (κ
        is its α); ``chunking`` takes only ``horizon`` (the chunk length L, stored as
        ``env.chunk``); ``terl`` takes no forecast or loss fields.
        Raises:
            ConfigError: a spec that contradicts the method (e.g. a κ for ``lc``).
        """
        if method not in METHODS:
            raise ConfigError(f"method must be one of {METHODS}, got {method!r}")
        if env.forecast is not None:
            raise ConfigError("give the forecast spec as RunConfig.for_method(..., forecast=...), not in env")
        terl = fields.pop("terl", None)
        if method == "terl" or terl is not None:
            terl = terl if isinstance(terl, TERLSpec) else TERLSpec(**_as_fields(terl))
        if method == "chunking":
            given = _as_fields(forecast)
            extra = sorted({*(k for k in given if k != "horizon"), *_as_fields(loss)})
            if extra:
                raise ConfigError(f"method 'chunking' takes only the chunk length L (horizon); remove {extra}")
            env = env.replace(chunk=int(given.get("horizon", ForecastSpec.horizon)))
            return cls(env=env, method=method, loss=None, terl=terl, **fields)
        if method in ("ppo", "terl"):
            if forecast or loss:
                given = sorted({*_as_fields(forecast), *_as_fields(loss)})
                raise ConfigError(f"method {method!r} trains the raw env without forecasts; remove {given}")
            return cls(env=env, method=method, loss=None, terl=terl, **fields)
        if not isinstance(forecast, ForecastSpec):
            defaults: dict[str, Any] = (
                {"kappa": 0.0} if method == "lc" else {"feedback": False} if method == "fao" else {}
            )
            forecast = ForecastSpec(**{**defaults, **_as_fields(forecast)})
        if not isinstance(loss, LossConditioningSpec):
            loss = LossConditioningSpec(**{**({"lam": 0.0} if method == "rc" else {}), **_as_fields(loss)})
        return cls(env=env.replace(forecast=forecast), method=method, loss=loss, terl=terl, **fields)

    # ------------------------------------------------------------------ views
    @property
    def forecast(self) -> ForecastSpec | None:
        """The FoRL forecast spec (``env.forecast``): L, κ, β, feedback."""
        return self.env.forecast

    @property
    def forl(self) -> bool:
        """True for the FoRL methods (the env is FoRL-wrapped, the learner FoRLPPO/FoRLA2C)."""
        return self.method in FORL_METHODS

    def resolved(self) -> RunConfig:
        """A copy with the env's :data:`ENV_DEFAULTS` filled in: ``n_envs`` / ``subprocess``
        when None, and env / SB3 options not given. Applying it twice changes nothing."""
        defaults = ENV_DEFAULTS.get(self.env.label, {})
        known = _sb3_options(self.algo.algo)  # PPO's defaults (batch_size, n_epochs) do not apply to A2C
        algo_defaults = {k: v for k, v in defaults.get("algo_kwargs", {}).items() if k in known}
        algo = dataclasses.replace(
            self.algo,
            kwargs={**algo_defaults, **self.algo.kwargs},
            n_envs=self.algo.n_envs if self.algo.n_envs is not None else defaults.get("n_envs", DEFAULT_N_ENVS),
            subprocess=self.algo.subprocess
            if self.algo.subprocess is not None
            else bool(defaults.get("subprocess", False)),
        )
        env = dataclasses.replace(self.env, kwargs={**defaults.get("env_kwargs", {}), **self.env.kwargs})
        return dataclasses.replace(self, env=env, algo=algo)

    def with_overrides(self, **overrides: Any) -> RunConfig:
        """A copy with :data:`FINETUNE_OVERRIDES` changed (κ, β: the forecast spec; λ, entropy
        heads: the loss spec). Raises ConfigError for other names or for method ppo."""
        bad = sorted(set(overrides) - set(FINETUNE_OVERRIDES))
        if bad:
            raise ConfigError(
                f"fine-tuning cannot change {bad} (the model's spaces depend on them); "
                f"it can change {list(FINETUNE_OVERRIDES)}"
            )
        if not overrides:
            return self
        if not self.forl:
            raise ConfigError(f"a ppo run has no forecast options to change (got {sorted(overrides)})")
        fc = {k: v for k, v in overrides.items() if k in ("kappa", "beta")}
        lc = {k: v for k, v in overrides.items() if k in ("lam", "entropy_heads")}
        env = self.env.replace(forecast=dataclasses.replace(self.env.forecast, **fc))
        return dataclasses.replace(self, env=env, loss=dataclasses.replace(self.loss, **lc))

    # ------------------------------------------------------------------ JSON
    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (what ``config.json`` holds); :func:`spec_from_dict` reads it back."""
        algo = dataclasses.asdict(self.algo)
        algo["net_arch"] = list(self.algo.net_arch)
        out = {
            "version": CONFIG_VERSION,
            "env": self.env.to_dict(),
            "method": self.method,
            "loss": None if self.loss is None else dataclasses.asdict(self.loss),
            "algo": algo,
            "timesteps": self.timesteps,
            "init_from": self.init_from,
            # written only when set, so configs without a team read (and compare) as before
            **({"partners": dict(self.partners)} if self.partners is not None else {}),
            **(
                {
                    "groups": self.groups
                    if isinstance(self.groups, str)
                    else {g: list(m) for g, m in self.groups.items()}
                }
                if self.groups is not None
                else {}
            ),
        }
        if self.terl is not None:  # only then: configs of the other methods read as before
            out["terl"] = {**dataclasses.asdict(self.terl), "predictor_arch": list(self.terl.predictor_arch)}
        return out

    @classmethod
    def from_dict(cls, data: Any, source: str = "config") -> RunConfig:
        """Validate and build a config from parsed JSON (the current format or the flat one of
        forl-ma ≤ 0.1, whose ``env_kwargs.glosa`` moves into ``env.glosa``).

        Args:
            data: the parsed JSON.
            source: how errors name the origin (a file path).
        Raises:
            ConfigError: unknown keys, wrong types, bad values — naming ``source`` and the key.
        """
        if not isinstance(data, Mapping):
            raise ConfigError(f"{source}: a run config must be a JSON object, got {type(data).__name__}")
        if not data:
            raise ConfigError(
                f"{source}: a run config must be a non-empty JSON object (an empty one would "
                "silently mean every default)"
            )
        try:
            require_finite("config", data)
            data = dict(data)
            if "version" not in data:
                data = _from_flat(data)
            version = data.pop("version")
            if version != CONFIG_VERSION:
                raise ConfigError(f"unsupported config version {version!r} (this forl-ma reads {CONFIG_VERSION})")
            return spec_from_dict(cls, data, "config")
        except (ValueError, TypeError) as exc:
            raise ConfigError(f"{source}: {exc}") from None


def _check_team_fields(config: RunConfig) -> None:
    """Validate (and freeze) ``partners`` and ``groups`` as far as possible without the env
    (unknown agents and mixed spaces are checked by :func:`forl_ma.runs.teams.plan_team`)."""
    partners, groups = config.partners, config.groups
    if partners is not None:
        if not isinstance(partners, Mapping) or not partners:
            raise ConfigError(f"partners must be a non-empty mapping agent → spec (or null), got {partners!r}")
        for name, spec in partners.items():
            if not isinstance(name, str) or not name:
                raise ConfigError(f"partners: agent names must be non-empty strings, got {name!r}")
            if not isinstance(spec, str) or not spec.strip():
                raise ConfigError(
                    f"partners.{name}: a partner spec is a string ('random', 'module:callable', a run folder "
                    f"or an SB3 .zip path), got {spec!r}"
                )
        object.__setattr__(config, "partners", dict(partners))
    if groups is None:
        return
    if isinstance(groups, str):
        if groups != "auto":
            raise ConfigError(f"groups must be 'auto', a mapping group → agents, or null; got {groups!r}")
        return
    if not isinstance(groups, Mapping) or not groups:
        raise ConfigError(f"groups must be 'auto', a non-empty mapping group → agents, or null; got {groups!r}")
    seen: dict[str, str] = {}
    frozen: dict[str, tuple[str, ...]] = {}
    for g, members in groups.items():
        if not isinstance(g, str) or not g:
            raise ConfigError(f"groups: group names must be non-empty strings, got {g!r}")
        if isinstance(members, (str, bytes)) or not isinstance(members, (list, tuple)) or not members:
            raise ConfigError(f"groups.{g} must be a non-empty list of agents, got {members!r}")
        for a in members:
            if not isinstance(a, str):
                raise ConfigError(f"groups.{g}: agent names must be strings, got {a!r}")
            if a in seen:
                raise ConfigError(f"agent {a!r} is in two groups: {seen[a]!r} and {g!r}")
            seen[a] = g
        frozen[g] = tuple(members)
    both = sorted(set(seen) & set(partners or {}))
    if both:
        raise ConfigError(f"agents {both} are both in a trained group and given a partner; choose one")
    object.__setattr__(config, "groups", frozen)


def load_config(path: str | Path) -> RunConfig:
    """Read and validate a run config file (``config.json``).

    Raises:
        FileNotFoundError: no such file. ConfigError: empty, not JSON, or not a valid
            config — the message names the file (and the line of a JSON error).
    """
    path = Path(path)
    text = path.read_text()
    if not text.strip():
        raise ConfigError(f"{path}: the file is empty (not a run config)")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ConfigError(f"{path}: not valid JSON: {exc}") from None
    return RunConfig.from_dict(data, source=str(path))


# ---------------------------------------------------------------------- typed JSON reading
def spec_from_dict(cls: type, data: Any, path: str) -> Any:
    """Build the frozen dataclass ``cls`` from JSON ``data``, checking every key and type
    against the field annotations (nested dataclasses, optionals, lists, objects).

    Raises:
        ConfigError: naming the dotted ``path`` of the first unknown key or wrong type.
    """
    if not isinstance(data, Mapping):
        raise ConfigError(f"{path} must be a JSON object, got {data!r}")
    hints = typing.get_type_hints(cls)
    names = [f.name for f in dataclasses.fields(cls) if f.init]
    unknown = sorted(set(data) - set(names))
    if unknown:
        raise ConfigError(f"{path}: unknown keys {unknown}; known: {names}")
    kwargs = {k: _coerce(hints[k], v, f"{path}.{k}") for k, v in data.items()}
    try:
        return cls(**kwargs)
    except ConfigError:
        raise
    except (ValueError, TypeError) as exc:
        raise ConfigError(f"{path}: {exc}") from None


def _coerce(tp: Any, value: Any, path: str) -> Any:
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        options = [a for a in args if a is not type(None)]
        if str in options and isinstance(value, str):
            return value
        options = [a for a in options if a is not str]  # not a string: read it as the other kind
        options = [a for a in options if typing.get_origin(a) is not typing.get_origin(typing.Callable[[], None])]
        if len(options) == 1:
            return _coerce(options[0], value, path)
        raise ConfigError(f"{path}: cannot read {value!r}")
    if dataclasses.is_dataclass(tp):
        return spec_from_dict(tp, value, path)
    if tp is Any:
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{path} must be true or false, got {value!r}")
        return value
    if tp is int:
        if not _is_int(value):
            raise ConfigError(f"{path} must be an integer, got {value!r}")
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{path} must be a number, got {value!r}")
        return float(value)
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{path} must be a string, got {value!r}")
        return value
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{path} must be a list, got {value!r}")
        return tuple(_coerce(args[0], v, f"{path}[{i}]") for i, v in enumerate(value))
    if origin in (Mapping, dict) or tp in (dict, Mapping):
        if not isinstance(value, Mapping):
            raise ConfigError(f"{path} must be a JSON object, got {value!r}")
        item = args[1] if len(args) == 2 else Any
        return {str(k): _coerce(item, v, f"{path}.{k}") for k, v in value.items()}
    raise ConfigError(f"{path}: unsupported field type {tp!r}")


_FLAT_KEYS = (
    "env",
    "env_kwargs",
    "method",
    "algo",
    "horizon",
    "kappa",
    "beta",
    "lam",
    "entropy_heads",
    "feedback",
    "timesteps",
    "seed",
    "n_envs",
    "subprocess",
    "net_arch",
    "algo_kwargs",
    "torch_threads",
    "init_from",
)


def _from_flat(data: dict) -> dict:
    """The flat ``config.json`` of forl-ma ≤ 0.1 in the current nested form."""
    unknown = sorted(set(data) - set(_FLAT_KEYS))
    if unknown:
        raise ConfigError(f"unknown keys {unknown}; known: {list(RunConfig.__dataclass_fields__)}")
    method = data.get("method", "rc+lc")
    env_kwargs = dict(data.get("env_kwargs") or {})
    glosa = env_kwargs.pop("glosa", None)
    forl = method != "ppo"
    pick = lambda cls: {k: data[k] for k in (f.name for f in dataclasses.fields(cls)) if k in data}  # noqa: E731
    env = {
        "env": data.get("env", "lunarlander_v0"),
        "kwargs": env_kwargs,
        "glosa": glosa,
        "forecast": pick(ForecastSpec) if forl else None,
    }
    algo = {
        "algo": data.get("algo", "ppo"),
        "kwargs": data.get("algo_kwargs", {}),
        **{k: data[k] for k in ("net_arch", "n_envs", "subprocess", "seed", "torch_threads") if k in data},
    }
    return {
        "version": CONFIG_VERSION,
        "env": env,
        "method": method,
        "loss": pick(LossConditioningSpec) if forl else None,
        "algo": algo,
        "timesteps": data.get("timesteps", 1_000_000),
        "init_from": data.get("init_from"),
    }


def _as_fields(spec: Any) -> dict[str, Any]:
    if spec is None:
        return {}
    if dataclasses.is_dataclass(spec):
        return dataclasses.asdict(spec)
    if isinstance(spec, Mapping):
        return dict(spec)
    raise ConfigError(f"expected a spec or a dict of its fields, got {type(spec).__name__}")


def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)
