"""Configuration of a GLOSA deployment on a traffic env (paper section 5, appendix A.2.1).

:class:`GlosaConfig` is a plain dataclass so that it travels through JSON (``--env-kwargs
'{"glosa": {...}}'``): :meth:`GlosaConfig.coerce` accepts ``None``, a config or a dict.
Units: m, s, m/s, m/s².
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from forl_ma.channels import ConfidenceFilter, DeliveryStage, HorizonCap, Latency, Loss
from forl_ma.glosa.queue_advisory import ADVISORY_FLAGS

__all__ = [
    "GlosaConfig",
    "PUBLISHER_KINDS",
    "ON_WRONG",
    "ADVISORY_COMPONENTS",
    "ADVISORY_VARIANTS",
    "DEFAULT_ADVISORY",
    "QUEUE_AWARE_V1",
]

#: The choices an advisory variant is made of: the flags of
#: :func:`forl_ma.glosa.queue_advisory.queue_aware_advisory` and two of the fleet:
#:
#: - ``"approach_range"``: a vehicle is advised only once it has driven ``insertion_clear_m``
#:   past where the fleet first saw it (never at insertion: a vehicle slowed on its
#:   insertion lane blocks the next insertion), so the range is clipped to the approach;
#: - ``"hysteresis"``: a commanded speed is changed only when the new advice differs by at
#:   least ``hysteresis_mps``, and a vehicle not under advice is advised only below
#:   v_max − ``hysteresis_mps`` (no flicker between advice and release);
#: - ``"speed_up"``: a vehicle that misses the green showing now at its allowed speed but
#:   catches it with speed factor 1.1 gets that factor until it passes the light (SUMO's
#:   ``device.glosa.max-speedfactor``);
#: - ``"free_discharge"``: no advice to a vehicle on the link's lane while the link is green
#:   and vehicles ahead of it are still halting (a queue discharging: capping its speed
#:   would only slow the discharge; with ``"queue"``);
#: - ``"halting_ahead"``: with ``"queue"``, the halting vehicles that delay the green showing
#:   now are those *ahead* of the vehicle on its lane (SUMO's lane count also holds the
#:   ones behind it, which made a vehicle behind a discharging queue wait for vehicles
#:   queued behind it).
#: - ``"green_no_slow"``: while the vehicle's link shows green, no advice to slow down if its
#:   earliest arrival (at ``a_max``) is at most ``fleet.GREEN_TOLERANCE_S`` (2 s) after the
#:   green ends: such a vehicle often still passes (faster than ``a_max``, or on the yellow),
#:   and slowing it to v_min made it stop at the red.
ADVISORY_COMPONENTS = ADVISORY_FLAGS + (
    "approach_range",
    "hysteresis",
    "speed_up",
    "free_discharge",
    "halting_ahead",
    "green_no_slow",
)
#: Named variants: ``"paper"`` is Algorithm 1 as published (paper appendix A.2.1);
#: ``"queue_aware"`` has the components that helped when measured alone and together
#: (``docs/glosa.md``); ``full_speed_arrival``, ``feasible_only``, ``hysteresis``,
#: ``free_discharge`` and ``halting_ahead`` did not and stay available for ablations.
#: ``"queue_aware"`` gained ``green_no_slow`` after the four-net benchmark; its earlier form
#: is :data:`QUEUE_AWARE_V1` (pass it as ``advisory=list(QUEUE_AWARE_V1)``).
QUEUE_AWARE_V1 = ("earliest_arrival", "release_on_green", "queue", "known_green", "approach_range", "speed_up")
ADVISORY_VARIANTS: dict[str, tuple[str, ...]] = {
    "paper": (),
    "queue_aware": QUEUE_AWARE_V1 + ("green_no_slow",),
}
#: The library's default variant (chosen on the benchmark of ``docs/glosa.md``).
DEFAULT_ADVISORY = "queue_aware"

#: What a light publishes (see :mod:`forl_ma.glosa.publishers`):
#:
#: - ``"auto"``: a light SUMO runs itself (``sumo_programs``) → ``"program"``; otherwise
#:   nothing when someone else (the FoRL wrapper) published for it at the current decision,
#:   else its fixed-time plan once it has followed that plan for a whole cycle (a light
#:   driven by ``FixedTimeController``: :class:`~forl_ma.glosa.publishers.AutoPublisher`),
#:   else ``"current"``;
#: - ``"current"``: the action in force (horizon 1 = one decision step, 3 s) — a PPO light;
#: - ``"fixed_time"``: the upcoming plan of the network's fixed-time program on the decision
#:   grid (``TrafficSignal.fixed_time_green``), for a light driven by ``FixedTimeController``;
#: - ``"program"``: the light is run by SUMO (``sumo_programs={tls: "static"|"actuated"}``);
#:   receivers read SUMO's plan directly (static: the whole cycle with SUMO's offset;
#:   actuated: the current phase until SUMO's announced next switch);
#: - ``"none"``: nothing (vehicles approaching it get no advice).
PUBLISHER_KINDS = ("auto", "current", "fixed_time", "program", "none")

#: Reaction of the fleet to a delivered forecast that turned out wrong (the light shows a
#: state the forecast did not announce for that second):
#:
#: - ``"replan"``: keep re-planning every second from the newest delivered information
#:   (the wrong forecast is replaced by the next message; the current second's observed
#:   state is not used);
#: - ``"release"``: release every vehicle of that light (``setSpeed(-1)``) and ignore that
#:   message until a newer one arrives.
ON_WRONG = ("replan", "release")


@dataclass
class GlosaConfig:
    """Options of the GLOSA fleet, the publishers and the channel.

    Fleet (Algorithm 1 parameters and how advice is applied):
        penetration: share of vehicles equipped with GLOSA, in [0, 1]; drawn per vehicle at
            its departure from a generator seeded with ``seed + episode``.
        seed: seed of the equipped-vehicle draw (and of the channel's loss stage).
        advisory: the advisory: a name of :data:`ADVISORY_VARIANTS` (``"paper"``: Algorithm
            1; ``"queue_aware"``, the default) or a list of :data:`ADVISORY_COMPONENTS` (an
            ablation: ``[]`` is the paper's, ``["queue"]`` the paper's plus queue awareness).
        range_m: activation range [m]: only equipped vehicles whose next light is at most
            this far (SUMO ``getNextTLS`` distance to the stop line) are advised; None: no
            fixed range (what the approach allows: with ``"approach_range"`` from
            ``insertion_clear_m`` past a vehicle's insertion, within ``horizon_s``).
        insertion_clear_m: with ``"approach_range"``: distance [m] a vehicle drives past
            where the fleet first saw it before it is advised.
        hysteresis_mps: with ``"hysteresis"``: smallest change of advice [m/s] acted on.
        v_min: lowest advised speed [m/s] when slowing for the next green.
        v_max: highest advised speed [m/s]; None → the vehicle's allowed speed on its lane
            (lane limit × its speed factor).
        a_max: acceleration [m/s²] assumed when checking whether an earlier green is
            reachable (Algorithm 1's a_max).
        horizon_s: activation horizon T_act [s]: no advice when the arrival second
            ⌊d/v⌋ is later.
        decel_s2: the largest speed reduction [m/s per s] the fleet commands per second
            (comfortable braking towards a lower advisory; SUMO's own safety braking is
            never limited: the speed mode keeps all of SUMO's checks).
        on_wrong: reaction to a forecast that turned out wrong, one of :data:`ON_WRONG`.
        publishers: ``{tls_id: kind}`` (kinds :data:`PUBLISHER_KINDS`); lights not named
            use ``default_publisher``.
        default_publisher: publisher kind of lights not in ``publishers``.
        plan_steps: decision steps a ``"fixed_time"`` light publishes (None: one cycle).
        lights: advise only vehicles approaching these lights (None: every light of the env).

    Channel delivery (:mod:`forl_ma.channels.delivery`, applied in this order):
        latency_s: fixed latency [s] ≥ 0 (0: none).
        loss: loss probability in [0, 1] per (message, receiver), seeded with ``seed``.
        horizon_cap: deliver at most this many announced steps (None: all).
        confidence_tau: drop forecast steps from the first one with probability < τ (None:
            no filter; messages without probabilities pass whole).
    """

    penetration: float = 1.0
    seed: int = 0
    advisory: Any = DEFAULT_ADVISORY
    range_m: float | None = None
    insertion_clear_m: float = 30.0
    hysteresis_mps: float = 0.5
    v_min: float = 5.0
    v_max: float | None = None
    a_max: float = 2.0
    horizon_s: float = 60.0
    decel_s2: float = 2.0
    on_wrong: str = "replan"
    publishers: dict = field(default_factory=dict)
    default_publisher: str = "auto"
    plan_steps: int | None = None
    lights: list | None = None
    latency_s: float = 0.0
    loss: float = 0.0
    horizon_cap: int | None = None
    confidence_tau: float | None = None

    def __post_init__(self) -> None:
        def num(name: str, low: float | None = 0.0, high: float | None = None, strict: bool = False) -> None:
            value = getattr(self, name)
            if isinstance(value, bool):
                raise TypeError(f"GlosaConfig.{name} must be a number, got {value!r}")
            try:
                x = float(value)
            except (TypeError, ValueError):
                raise TypeError(f"GlosaConfig.{name} must be a number, got {value!r}") from None
            if (
                math.isnan(x)
                or (low is not None and (x < low or (strict and x == low)))
                or (high is not None and x > high)
            ):
                bound = f"{'>' if strict else '>='} {low}" + (f" and <= {high}" if high is not None else "")
                raise ValueError(f"GlosaConfig.{name} must be {bound}, got {value!r}")
            setattr(self, name, x)

        num("penetration", 0.0, 1.0)
        if self.range_m is not None:
            num("range_m", 0.0, strict=True)
        num("insertion_clear_m", 0.0)
        num("hysteresis_mps", 0.0)
        if isinstance(self.advisory, str):
            if self.advisory not in ADVISORY_VARIANTS:
                raise ValueError(
                    f"GlosaConfig.advisory must be one of {sorted(ADVISORY_VARIANTS)} or a list of "
                    f"{ADVISORY_COMPONENTS}, got {self.advisory!r}"
                )
        elif isinstance(self.advisory, (list, tuple, set, frozenset)):
            bad = [c for c in self.advisory if c not in ADVISORY_COMPONENTS]
            if bad:
                raise ValueError(f"GlosaConfig.advisory: unknown components {bad}; known: {ADVISORY_COMPONENTS}")
            self.advisory = [c for c in ADVISORY_COMPONENTS if c in set(self.advisory)]
        else:
            raise TypeError(
                f"GlosaConfig.advisory must be a variant name or a list of components, got {self.advisory!r}"
            )
        num("v_min", 0.0)
        if self.v_max is not None:
            num("v_max", 0.0, strict=True)
            if self.v_min > self.v_max:
                raise ValueError(f"GlosaConfig.v_min ({self.v_min}) must not exceed v_max ({self.v_max})")
        num("a_max", 0.0, strict=True)
        num("horizon_s", 0.0)
        num("decel_s2", 0.0, strict=True)
        num("latency_s", 0.0)
        if not math.isfinite(self.latency_s):
            raise ValueError(f"GlosaConfig.latency_s must be finite, got {self.latency_s!r}")
        num("loss", 0.0, 1.0)
        if self.confidence_tau is not None:
            num("confidence_tau", 0.0, 1.0)
        if self.horizon_cap is not None and (
            isinstance(self.horizon_cap, bool) or int(self.horizon_cap) != self.horizon_cap or self.horizon_cap < 1
        ):
            raise ValueError(f"GlosaConfig.horizon_cap must be an integer >= 1 or None, got {self.horizon_cap!r}")
        if self.plan_steps is not None and (
            isinstance(self.plan_steps, bool) or int(self.plan_steps) != self.plan_steps or self.plan_steps < 1
        ):
            raise ValueError(f"GlosaConfig.plan_steps must be an integer >= 1 or None, got {self.plan_steps!r}")
        if isinstance(self.seed, bool) or int(self.seed) != self.seed:
            raise ValueError(f"GlosaConfig.seed must be an integer, got {self.seed!r}")
        self.seed = int(self.seed)
        if self.on_wrong not in ON_WRONG:
            raise ValueError(f"GlosaConfig.on_wrong must be one of {ON_WRONG}, got {self.on_wrong!r}")
        if self.default_publisher not in PUBLISHER_KINDS:
            raise ValueError(
                f"GlosaConfig.default_publisher must be one of {PUBLISHER_KINDS}, got {self.default_publisher!r}"
            )
        if not isinstance(self.publishers, Mapping):
            raise TypeError(f"GlosaConfig.publishers must be a dict {{tls_id: kind}}, got {self.publishers!r}")
        self.publishers = dict(self.publishers)
        for tls, kind in self.publishers.items():
            if kind not in PUBLISHER_KINDS:
                raise ValueError(f"GlosaConfig.publishers[{tls!r}] must be one of {PUBLISHER_KINDS}, got {kind!r}")
        if self.lights is not None:
            if isinstance(self.lights, str):
                self.lights = [self.lights]
            self.lights = list(self.lights)

    # ------------------------------------------------------------ conversions
    @classmethod
    def coerce(cls, value: GlosaConfig | Mapping[str, Any] | None) -> GlosaConfig | None:
        """``None`` → None, a config → itself, a dict → ``GlosaConfig(**dict)`` (unknown keys
        raise ``TypeError`` naming them and the known ones)."""
        if value is None or isinstance(value, cls):
            return value
        if isinstance(value, Mapping):
            names = {f.name for f in dataclasses.fields(cls)}
            unknown = sorted(set(value) - names)
            if unknown:
                raise TypeError(f"unknown GLOSA options {unknown}; known: {sorted(names)}")
            return cls(**dict(value))
        raise TypeError(f"glosa must be None, a GlosaConfig or a dict, got {type(value).__name__}")

    def to_dict(self) -> dict:
        """JSON-ready dict (``GlosaConfig.coerce(cfg.to_dict()) == cfg``)."""
        return dataclasses.asdict(self)

    def delivery_stages(self) -> list[DeliveryStage]:
        """The channel's delivery stages for these options (empty list: perfect delivery)."""
        stages: list[DeliveryStage] = []
        if self.latency_s > 0:
            stages.append(Latency(self.latency_s))
        if self.loss > 0:
            stages.append(Loss(self.loss, seed=self.seed))
        if self.horizon_cap is not None:
            stages.append(HorizonCap(int(self.horizon_cap)))
        if self.confidence_tau is not None:
            stages.append(ConfidenceFilter(self.confidence_tau))
        return stages

    @property
    def components(self) -> frozenset[str]:
        """The advisory components in force (:data:`ADVISORY_COMPONENTS`)."""
        if isinstance(self.advisory, str):
            return frozenset(ADVISORY_VARIANTS[self.advisory])
        return frozenset(self.advisory)

    def publisher_kind(self, tls_id: str) -> str:
        return self.publishers.get(tls_id, self.default_publisher)
