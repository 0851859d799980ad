"""Put GLOSA on a traffic env using only its hooks: :func:`attach_glosa` → :class:`GlosaSystem`.

``attach_glosa(env, config)`` on a freshly built :class:`forl_ma.envs.tsc.TSCParallelEnv`
(in the process that will run it — e.g. inside a worker's env factory — and before the first
``reset``) uses

- the channel it is given (made by :func:`glosa_channel`: a
  :class:`~forl_ma.glosa.publishers.RecordingChannel` with the config's delivery stages); the
  caller hands the same channel to ``FoRLWrapper(env, ..., channel=channel)`` so the lights'
  announcements reach the fleet (:func:`forl_ma.envs.spec.build_env` does this);
- one publisher per light that is not announced by someone else (config ``publishers``);
- the :class:`~forl_ma.glosa.fleet.GlosaFleet`,

and registers a reset listener (new episode: channel, publishers and fleet reset) and a step
listener (each simulated second: publishers, then the fleet). Nothing is sent to SUMO before
the first reset. The system is also stored as ``env.glosa``.

Episode metrics split by vehicle group: :meth:`GlosaSystem.split_metrics` (groups ``all``,
``equipped``, ``unequipped``; each :func:`forl_ma.envs.tsc.metrics.summarize` of the env's
``vehicle_records``: ``mean_waiting_time_s`` [s], ``stops_per_vehicle``, ``total_co2_kg`` [kg]
— per-group CO2 needs the env's ``emissions_device=True``, else NaN) and
:meth:`GlosaSystem.episode_metrics` (the same, flat: ``equipped_mean_waiting_time_s`` ..., plus
the fleet's counters as ``glosa_*``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from forl_ma.envs.tsc.metrics import summarize
from forl_ma.glosa.config import GlosaConfig
from forl_ma.glosa.fleet import GlosaFleet
from forl_ma.glosa.publishers import (
    AutoPublisher,
    CurrentActionPublisher,
    FixedTimePublisher,
    Publisher,
    RecordingChannel,
    SumoProgramPlan,
    last_decision_time,
)

__all__ = ["GlosaSystem", "attach_glosa", "glosa_channel", "GROUPS"]

GROUPS = ("all", "equipped", "unequipped")


class GlosaSystem:
    """Channel + publishers + fleet on one traffic env (build it with :func:`attach_glosa`).

    Attributes:
        config: the :class:`GlosaConfig`.
        channel: the :class:`RecordingChannel` the fleet reads.
        publishers: ``{tls_id: Publisher}`` of lights announced from inside the env.
        plans: ``{tls_id: SumoProgramPlan}`` of lights SUMO runs (read directly).
        fleet: the :class:`GlosaFleet`.
        episode: episodes started so far.
    """

    def __init__(
        self, env, config: GlosaConfig | Mapping[str, Any] | None = None, channel: RecordingChannel | None = None
    ):
        cfg = GlosaConfig.coerce(config) if config is not None else GlosaConfig()
        for name in ("signals", "add_step_listener", "add_reset_listener", "delta_t"):
            if not hasattr(env, name):
                raise TypeError(f"attach_glosa needs a TSCParallelEnv (missing {name!r}); got {type(env).__name__}")
        self.env = env
        self.config = cfg
        signals = env.signals
        sumo_programs = dict(getattr(env, "sumo_programs", {}) or {})
        for tls in list(cfg.publishers) + list(cfg.lights or []):
            if tls not in signals:
                raise ValueError(f"GLOSA config names unknown traffic light {tls!r}; lights: {sorted(signals)}")
        self.lights = tuple(cfg.lights) if cfg.lights is not None else tuple(signals)
        self.channel = channel if channel is not None else glosa_channel(cfg)
        if not isinstance(self.channel, RecordingChannel):
            raise TypeError(f"GLOSA needs a RecordingChannel (see glosa_channel), got {type(self.channel).__name__}")
        self.publishers: dict[str, Publisher] = {}
        self.plans: dict[str, SumoProgramPlan] = {}
        for tls, ts in signals.items():
            kind = cfg.publisher_kind(tls)
            external = sumo_programs.get(tls)
            if kind == "auto":
                kind = "program" if external else "auto"
            if kind == "program":
                if not external:
                    raise ValueError(
                        f"GLOSA publisher 'program' for {tls!r} needs the light run by SUMO "
                        f"(sumo_programs={{{tls!r}: 'static'|'actuated'}})"
                    )
                self.plans[tls] = SumoProgramPlan(tls, external, ts.link_lanes)
            elif kind == "auto":
                self.publishers[tls] = AutoPublisher(tls, ts, steps=cfg.plan_steps)
            elif kind == "current":
                self.publishers[tls] = CurrentActionPublisher(tls, ts)
            elif kind == "fixed_time":
                self.publishers[tls] = FixedTimePublisher(tls, ts, steps=cfg.plan_steps)
        self.fleet = GlosaFleet(
            cfg, signals, self.channel, self.lights, plans={t: p for t, p in self.plans.items() if t in self.lights}
        )
        self.episode = 0
        self._start = 0.0
        env.add_reset_listener(self._on_reset)
        env.add_step_listener(self._on_second)
        env.glosa = self

    # ------------------------------------------------------------ hooks
    def _on_reset(self, env) -> None:
        self.channel.reset(seed=self.config.seed + self.episode)
        self.fleet.reset(self.episode, now=float(env.sim_time))
        for pub in self.publishers.values():
            pub.reset()
        self.episode += 1
        self._start = float(env.sim_time) + float(getattr(env, "warmup_seconds", 0))

    def _on_second(self, env) -> None:
        now = float(env.sim_time)
        t_d = last_decision_time(now, self._start, float(env.delta_t))
        if t_d is not None:
            for pub in self.publishers.values():
                pub.maybe_publish(env, self.channel, t_d)
        self.fleet.step(env)

    # ------------------------------------------------------------ metrics
    def group_of(self, vehicle_id: str) -> str:
        """``"equipped"`` or ``"unequipped"`` (vehicles the fleet never saw: unequipped)."""
        return "equipped" if self.fleet.equipped.get(vehicle_id, False) else "unequipped"

    def split_metrics(self, records=None) -> dict[str, dict[str, float]]:
        """``{group: summarize(records of the group)}`` for :data:`GROUPS` of the last episode
        (``records`` default: ``env.vehicle_records``). An empty group has zero counts and NaN
        means (e.g. the unequipped group at penetration 1)."""
        recs = list(self.env.vehicle_records if records is None else records)
        out = {"all": summarize(recs)}
        for g in ("equipped", "unequipped"):
            group = [r for r in recs if self.group_of(r.vehicle_id) == g]
            m = summarize(group)
            if not group:
                m = {k: (0.0 if k in ("vehicles", "throughput") else float("nan")) for k in m}
            out[g] = m
        return out

    def episode_metrics(self, records=None) -> dict[str, float]:
        """Flat metrics of the last episode: ``{group}_{metric}`` for the equipped and
        unequipped groups, and ``glosa_{counter}`` for the fleet's :attr:`GlosaFleet.stats`."""
        out: dict[str, float] = {}
        for g, m in self.split_metrics(records).items():
            if g == "all":
                continue
            for k, v in m.items():
                out[f"{g}_{k}"] = v
        for k, v in self.fleet.stats.items():
            out[f"glosa_{k}"] = float(v)
        return out


def glosa_channel(config: GlosaConfig | Mapping[str, Any] | None = None) -> RecordingChannel:
    """The channel a GLOSA deployment reads: a :class:`RecordingChannel` with ``config``'s
    delivery stages (latency, loss, horizon cap, confidence filter)."""
    cfg = GlosaConfig.coerce(config) if config is not None else GlosaConfig()
    return RecordingChannel(cfg.delivery_stages())


def attach_glosa(
    env, config: GlosaConfig | Mapping[str, Any] | None = None, channel: RecordingChannel | None = None
) -> GlosaSystem:
    """Enable GLOSA on ``env`` (a :class:`~forl_ma.envs.tsc.TSCParallelEnv`, not yet reset or
    between episodes).

    Args:
        env: the traffic env.
        config: a :class:`GlosaConfig`, a dict of its fields, or None (defaults).
        channel: the channel the lights publish on and the fleet reads (give the same one to
            the FoRL wrapper); None: a new :func:`glosa_channel`, then ``system.channel``.
    Returns:
        the :class:`GlosaSystem` (also ``env.glosa``, which splits the env's episode metrics
        by vehicle group). Call it once per env.
    """
    if getattr(env, "glosa", None) is not None and isinstance(env.glosa, GlosaSystem):
        raise RuntimeError("GLOSA is already attached to this env")
    return GlosaSystem(env, config, channel)
