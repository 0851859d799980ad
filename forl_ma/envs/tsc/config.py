"""The traffic env's settings as one frozen, validated value: :class:`TrafficConfig`.

:class:`~forl_ma.envs.tsc.parallel_env.TSCParallelEnv` takes the same keyword arguments as
the config's fields (``TSCParallelEnv(net, rou, delta_t=3)`` builds
``TrafficConfig(net_file=net, route_file=rou, delta_t=3)``) or a ready ``config=``. Every check
that needs no network file happens here, before SUMO or any file is touched; checks that need
the network (unknown light ids, timings per light) happen when the env reads it.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from forl_ma.envs.tsc.demand import DemandSpec
from forl_ma.envs.tsc.measurements import CO2_MODES, WAITING_MODES
from forl_ma.envs.tsc.perturbation import check_perturbation
from forl_ma.envs.tsc.rewards import DEFAULT_WEIGHTS
from forl_ma.envs.tsc.simulation import BACKENDS
from forl_ma.utils.validation import require_finite

__all__ = ["FrozenMapping", "RENDER_MODES", "SUMO_PROGRAMS", "TrafficConfig"]

#: What ``sumo_programs`` may hand a light to: the network's fixed-time plan or an actuated one.
SUMO_PROGRAMS = ("static", "actuated")
#: ``render_mode`` values besides None.
RENDER_MODES = ("human", "rgb_array")


class FrozenMapping(Mapping):
    """A read-only, picklable copy of a mapping (a config's dict-valued fields)."""

    __slots__ = ("_data",)

    def __init__(self, data: Mapping | None = None) -> None:
        object.__setattr__(self, "_data", dict(data or {}))

    def __getitem__(self, key):
        return self._data[key]

    def __iter__(self):
        return iter(self._data)

    def __len__(self) -> int:
        return len(self._data)

    def __repr__(self) -> str:
        return repr(self._data)

    def __reduce__(self):
        return (FrozenMapping, (self._data,))


def _frozen_mapping(value: Mapping | None) -> FrozenMapping:
    return FrozenMapping(value)


@dataclass(frozen=True)
class TrafficConfig:
    """Everything that defines one traffic-signal env (paper appendix A.2), validated.

    Args:
        net_file: SUMO ``.net.xml`` (stored as an absolute path).
        route_file: SUMO ``.rou.xml`` (absolute path); may be None when ``demand`` is given.
        demand: generated fringe-to-fringe demand instead of ``route_file``: veh/h per approach
            as a number, a profile name, a mapping ``{approach edge: veh/h}`` or a callable
            ``(t [s], approach index, approach id) -> veh/h`` (:mod:`.demand`).
        seed: SUMO ``--seed`` of the first episode; episode k uses ``seed + k`` unless
            ``reset(seed=...)`` is given. Same seed → identical observations and rewards.
        begin_seconds: SUMO ``--begin`` [s] (e.g. 25200 for RESCO's cologne maps), ≥ 0.
        episode_seconds: simulated seconds per episode after the warm-up [s], ≥ 1 (truncation).
        warmup_seconds: simulated seconds before the first decision [s], ≥ 0.
        delta_t: decision period [s], integer ≥ 1.
        yellow_time: yellow shown at a phase change [s], integer ≥ 0; None takes the network's
            own yellow duration.
        all_red_time: all-red after the yellow [s], integer ≥ 0; None takes the network's own
            all-red (clearance) duration (0 when its program has no all-red phase).
        min_green: shortest green before another phase may be chosen [s], integer ≥ 0.
        obs_distance_m: range of the default observation's cell occupancy upstream of the
            stop line [m], > 0.
        cell_length_m: cell length of the default observation [m], > 0.
        reward_weights: weights of the paper reward's terms ``waiting`` [1/(veh·s)],
            ``braking`` [1/(m/s²)], ``co2`` [1/g] (:mod:`.rewards`).
        reward_scale: factor on the paper reward (dimensionless).
        observation: a registered observation name (``"default"``), an import path
            ``"pkg.mod:name"``, or an object with ``space(signal)`` and
            ``__call__(signal, measurement)`` (:class:`.observations.ObservationFunction`).
        reward: a registered reward name (``"paper"``), an import path, or a callable
            ``(terms, measurement) -> float`` (:class:`.rewards.RewardFunction`).
        backend: ``"libsumo"`` (one simulation per process) or ``"traci"``.
        render_mode: None, ``"human"`` (sumo-gui; needs ``backend="traci"``) or ``"rgb_array"``.
        sumo_programs: ``{tls_id: "static" | "actuated"}``: lights run by SUMO instead of the
            actions (baselines); their actions are validated but not applied.
        co2: ``"all"`` (network CO2 every second: the episode's ``total_co2_kg``),
            ``"incoming"`` (only the controlled incoming lanes) or ``"none"``.
        waiting: where the waiting vehicle-seconds (the ``waiting`` reward term,
            ``SignalMeasurement.waiting_veh_s``) come from: ``"exact"`` (default: halting
            vehicles read on every incoming lane every second) or ``"meandata"`` (opt-in, faster:
            SUMO's laneData totals read once per decision; 0-0.2 % lower, see
            :mod:`.measurements`).
        vehicle_records: record every vehicle's trip (SUMO's tripinfo device), the source of
            the episode metrics; False uses the lane counters instead.
        emissions_device: also run SUMO's emissions device (per-vehicle CO2; about 2x slower);
            needs ``vehicle_records``.
        time_to_teleport: SUMO ``--time-to-teleport`` [s] (-1 disables teleports).
        sumo_warnings: print SUMO's warnings (teleports, emergency braking, vehicles that
            could not be inserted ...) to stderr; False (default) passes ``--no-warnings``.
        tls_ids: control only these lights (None: every light with a green phase).
        additional_files: extra SUMO ``-a`` files (absolute paths).
        sumo_args: raw extra SUMO options, appended last.
        perturbation_share: share ρ ∈ [0, 1] of vehicles that appear unexpectedly
            ``perturbation_distance_m`` before their first edge's end (Table 4a; :mod:`.perturbation`).
        perturbation_distance_m: where those vehicles appear, before the edge's end [m], > 0.
    """

    net_file: str
    route_file: str | None = None
    demand: DemandSpec | None = None
    seed: int = 0
    begin_seconds: int = 0
    episode_seconds: int = 3600
    warmup_seconds: int = 0
    delta_t: int = 3
    yellow_time: int | None = 3
    all_red_time: int | None = 0
    min_green: int = 0
    obs_distance_m: float = 100.0
    cell_length_m: float = 10.0
    reward_weights: Mapping[str, float] = field(default_factory=lambda: _frozen_mapping(DEFAULT_WEIGHTS))
    reward_scale: float = 1.0
    observation: Any = "default"
    reward: Any = "paper"
    backend: str = "libsumo"
    render_mode: str | None = None
    sumo_programs: Mapping[str, str] = field(default_factory=lambda: _frozen_mapping(None))
    co2: str = "all"
    waiting: str = "exact"
    vehicle_records: bool = True
    emissions_device: bool = False
    time_to_teleport: float = 300
    sumo_warnings: bool = False
    tls_ids: tuple[str, ...] | None = None
    additional_files: tuple[str, ...] = ()
    sumo_args: tuple[str, ...] = ()
    perturbation_share: float = 0.0
    perturbation_distance_m: float = 50.0

    def __post_init__(self) -> None:
        numbers = {
            f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name not in ("observation", "reward")
        }
        require_finite("traffic config", {k: v for k, v in numbers.items() if not callable(v)})
        if self.render_mode is not None and self.render_mode not in RENDER_MODES:
            raise ValueError(f"render_mode must be None or one of {list(RENDER_MODES)}, got {self.render_mode!r}")
        if self.render_mode == "human" and self.backend != "traci":
            raise ValueError('render_mode="human" opens sumo-gui, which needs backend="traci"')
        if self.backend not in BACKENDS:
            raise ValueError(f"backend must be 'libsumo' or 'traci', got {self.backend!r}")
        if self.co2 not in CO2_MODES:
            raise ValueError(f"co2 must be one of {CO2_MODES}, got {self.co2!r}")
        if self.waiting not in WAITING_MODES:
            raise ValueError(f"waiting must be one of {WAITING_MODES}, got {self.waiting!r}")
        _whole("episode_seconds", self.episode_seconds, minimum=1, what="a positive integer")
        _whole("warmup_seconds", self.warmup_seconds, minimum=0, what="a non-negative integer")
        _whole("begin_seconds", self.begin_seconds, minimum=0, what="a non-negative integer")
        if self.emissions_device and not self.vehicle_records:
            raise ValueError("emissions_device=True needs vehicle_records=True (CO2 is stored in the records)")
        if not isinstance(self.net_file, (str, os.PathLike)):
            raise ValueError(f"net_file must be a path, got {type(self.net_file).__name__}")
        self._set("net_file", os.path.abspath(os.fspath(self.net_file)))
        if self.demand is None and self.route_file is None:
            raise ValueError("give route_file=... or demand=... (no traffic otherwise)")
        if self.demand is not None:
            self._set("route_file", None)
        else:
            self._set("route_file", os.path.abspath(os.fspath(self.route_file)))
        self._set("reward_weights", _frozen_mapping(self.reward_weights))
        self._set("reward_scale", float(self.reward_scale))
        programs = _frozen_mapping(self.sumo_programs)
        for tid, prog in programs.items():
            if prog not in SUMO_PROGRAMS:
                raise ValueError(f"sumo_programs[{tid!r}] must be one of {SUMO_PROGRAMS}, got {prog!r}")
        self._set("sumo_programs", programs)
        for name in ("episode_seconds", "warmup_seconds", "begin_seconds"):
            self._set(name, int(getattr(self, name)))
        self._set("vehicle_records", bool(self.vehicle_records))
        self._set("emissions_device", bool(self.emissions_device))
        self._set("sumo_warnings", bool(self.sumo_warnings))
        if self.tls_ids is not None:
            self._set("tls_ids", tuple(self.tls_ids))
        self._set("additional_files", tuple(os.path.abspath(os.fspath(f)) for f in _seq(self.additional_files)))
        self._set("sumo_args", tuple(str(a) for a in _seq(self.sumo_args)))
        check_perturbation(self.perturbation_share, self.perturbation_distance_m)

    def _set(self, name: str, value: Any) -> None:
        object.__setattr__(self, name, value)

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """The keyword arguments a config (and the env) accepts."""
        return tuple(f.name for f in dataclasses.fields(cls))


def _whole(name: str, value: Any, *, minimum: int, what: str) -> None:
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, float))
        or not math.isfinite(value)
        or int(value) != value
        or value < minimum
    ):
        raise ValueError(f"{name} must be {what}, got {value!r}")


def _seq(value: Any) -> Sequence:
    if isinstance(value, (str, bytes)):
        return (value,)
    return tuple(value)
