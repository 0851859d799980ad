"""One way to build an env: :class:`EnvSpec` says what, :func:`build_env` builds it.

Composition, innermost first (each layer only when its option is set)::

    raw env (a registered name, an import path or a callable; AEC envs converted)
      → GLOSA (vehicles reading the lights' announcements; a traffic env only)
      → forecast sharing (agents observe their neighbours' delivered forecasts)
      → FoRL wrapper (chosen agents announce their next L actions, eq. 4–8)
        or open-loop chunking (every agent commits to L actions; the ``chunking`` baseline)

One message channel joins the layers: GLOSA's recording channel when GLOSA is on, else a plain
:class:`~forl_ma.channels.Channel` when forecast sharing is on, else none. It is created here
and handed to each layer explicitly. Training, evaluation, fine-tuning, probes, the GLOSA table,
the demo and the benchmarks all build their envs through :func:`build_env`; an
:class:`EnvSpec` is picklable (a worker process receives it and builds its own env) and JSON
ready (:meth:`EnvSpec.to_dict`), so a run folder records the env it was trained on.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from pettingzoo import ParallelEnv

from forl_ma.baselines.chunking import OpenLoopChunkWrapper
from forl_ma.channels import Channel
from forl_ma.coupling.forecast_sharing import ForecastSharingWrapper
from forl_ma.envs.registry import env_factory, env_label, make_parallel_env, register_env
from forl_ma.forl.spec import ForecastSpec
from forl_ma.forl.wrapper import FoRLWrapper
from forl_ma.glosa.attach import attach_glosa, glosa_channel
from forl_ma.glosa.config import GlosaConfig
from forl_ma.utils.validation import require_finite

__all__ = ["EnvSpec", "SharingSpec", "build_env", "register_env"]


@dataclass(frozen=True)
class SharingSpec:
    """Forecast sharing between agents (:class:`~forl_ma.coupling.ForecastSharingWrapper`).

    Attributes:
        neighbours: ``{agent: [sender, ...]}`` whose delivered forecasts the agent observes;
            None: chain neighbours (agent i receives from i−1 and i+1).
        horizon: H ≥ 1, announced decision steps encoded per sender [steps].
        uniform: give every agent the same observation space (parameter sharing needs it).
    """

    neighbours: Mapping[str, tuple[str, ...]] | None = None
    horizon: int = 5
    uniform: bool = True

    def __post_init__(self) -> None:
        if isinstance(self.horizon, bool) or not isinstance(self.horizon, int) or self.horizon < 1:
            raise ValueError(f"sharing.horizon must be an integer ≥ 1, got {self.horizon!r}")
        if not isinstance(self.uniform, bool):
            raise TypeError(f"sharing.uniform must be True or False, got {self.uniform!r}")
        if self.neighbours is not None:
            if not isinstance(self.neighbours, Mapping):
                raise TypeError(f"sharing.neighbours must be a dict {{agent: [senders]}}, got {self.neighbours!r}")
            object.__setattr__(
                self,
                "neighbours",
                {str(a): ((s,) if isinstance(s, str) else tuple(s)) for a, s in self.neighbours.items()},
            )


@dataclass(frozen=True)
class EnvSpec:
    """Everything that defines an env a FoRL agent acts in (what :func:`build_env` builds).

    Attributes:
        env: a registered name (``"intersection_v0"``), a module path exposing
            ``parallel_env()`` (``"pettingzoo.sisl.pursuit_v6"``), ``"package.module:factory"``,
            or (in Python) a callable returning a parallel or AEC env.
        kwargs: the env's keyword options (JSON values).
        glosa: GLOSA options (:class:`~forl_ma.glosa.GlosaConfig` fields) or None (no GLOSA);
            traffic envs only.
        sharing: forecast sharing between agents (:class:`SharingSpec`) or None.
        forecast: the FoRL wrapper's settings (:class:`~forl_ma.forl.ForecastSpec`) or None
            for the raw env (no announcements: plain PPO).
        agents: the agents that announce forecasts; None: all of them.
        chunk: open-loop chunk length L ≥ 1 (:class:`~forl_ma.baselines.chunking.OpenLoopChunkWrapper`:
            every agent commits to L actions per decision) or None; not with ``forecast``.
    """

    env: str | Callable[..., Any] = "lunarlander_v0"
    kwargs: Mapping[str, Any] = field(default_factory=dict)
    glosa: Mapping[str, Any] | None = None
    sharing: SharingSpec | None = None
    forecast: ForecastSpec | None = None
    agents: tuple[str, ...] | None = None
    chunk: int | None = None

    def __post_init__(self) -> None:
        env_factory(self.env)  # an unknown name or a bad import path fails here, naming the env
        if not isinstance(self.kwargs, Mapping):
            raise TypeError(f"env kwargs must be a dict, got {type(self.kwargs).__name__}")
        object.__setattr__(self, "kwargs", dict(require_finite("env_kwargs", self.kwargs)))
        if "glosa" in self.kwargs:
            raise ValueError("GLOSA is not an env option: give it as EnvSpec(glosa={...}) (CLI: --glosa '{...}')")
        if self.glosa is not None:
            GlosaConfig.coerce(require_finite("glosa", self.glosa))  # unknown keys and bad values fail here
            object.__setattr__(self, "glosa", dict(self.glosa))
        if self.sharing is not None and not isinstance(self.sharing, SharingSpec):
            raise TypeError(f"sharing must be a SharingSpec or None, got {type(self.sharing).__name__}")
        if self.forecast is not None and not isinstance(self.forecast, ForecastSpec):
            raise TypeError(f"forecast must be a ForecastSpec or None, got {type(self.forecast).__name__}")
        if self.agents is not None:
            if isinstance(self.agents, str) or not all(isinstance(a, str) for a in self.agents):
                raise TypeError(f"agents must be a list of agent names, got {self.agents!r}")
            agents = tuple(self.agents)
            if not agents:
                raise ValueError("agents must name at least one agent (None: all agents)")
            if len(set(agents)) != len(agents):
                raise ValueError(f"agents lists an agent twice: {list(agents)}")
            object.__setattr__(self, "agents", agents)
        if self.chunk is not None:
            if isinstance(self.chunk, bool) or not isinstance(self.chunk, int) or self.chunk < 1:
                raise ValueError(f"chunk must be an integer ≥ 1 or None, got {self.chunk!r}")
            if self.forecast is not None:
                raise ValueError("chunk (open-loop chunking) and forecast (FoRL) exclude each other")

    @property
    def label(self) -> str:
        """The env reference as text (a callable as ``module:qualname``)."""
        return env_label(self.env)

    def replace(self, **changes: Any) -> EnvSpec:
        """A copy with ``changes`` (``kwargs`` given here are merged into the current ones)."""
        if "kwargs" in changes:
            changes["kwargs"] = {**self.kwargs, **changes["kwargs"]}
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict; a callable env is written as ``module:qualname`` (importable when the
        callable is a module-level function)."""
        out = dataclasses.asdict(self)
        out["env"] = self.label
        if self.agents is not None:
            out["agents"] = list(self.agents)
        if self.sharing is not None and self.sharing.neighbours is not None:
            out["sharing"]["neighbours"] = {a: list(s) for a, s in self.sharing.neighbours.items()}
        if self.chunk is None:  # only when set: specs without chunking read as before
            del out["chunk"]
        return out


def build_env(spec: EnvSpec) -> ParallelEnv:
    """Build the env ``spec`` describes: raw env → GLOSA → forecast sharing → FoRL wrapper.

    Args:
        spec: the :class:`EnvSpec`.
    Returns:
        the outermost env. The raw env is ``env.unwrapped``; with GLOSA, its
        :class:`~forl_ma.glosa.GlosaSystem` is ``env.unwrapped.glosa``.
    Raises:
        ValueError, TypeError: a bad env reference or options (the raw env is closed again
            when a later layer rejects the spec).
    """
    raw = make_parallel_env(spec.env, **spec.kwargs)
    try:
        env: ParallelEnv = raw
        step_length = float(getattr(raw, "delta_t", 1.0))
        channel = None
        if spec.glosa is not None:
            config = GlosaConfig.coerce(spec.glosa)
            channel = glosa_channel(config)
            attach_glosa(raw, config, channel=channel)
        if spec.sharing is not None:
            channel = channel if channel is not None else Channel()
            share = spec.sharing
            neighbours = None if share.neighbours is None else {a: list(s) for a, s in share.neighbours.items()}
            env = ForecastSharingWrapper(
                env, channel, neighbours, horizon=share.horizon, step_length=step_length, uniform=share.uniform
            )
        if spec.forecast is not None:
            env = FoRLWrapper(
                env, **dataclasses.asdict(spec.forecast), agents=spec.agents, channel=channel, step_length=step_length
            )
        elif spec.agents is not None:
            raise ValueError("agents chooses FoRL agents; it needs a forecast spec")
        if spec.chunk is not None:
            env = OpenLoopChunkWrapper(env, spec.chunk)
        return env
    except Exception:
        raw.close()
        raise
