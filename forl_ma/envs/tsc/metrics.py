"""Episode metrics from per-vehicle records (SUMO's tripinfo device, computed in C++).

Each vehicle that departed gets a :class:`VehicleRecord`: read through libsumo as it arrives
(:mod:`forl_ma.envs.tsc.trips`), or parsed from a ``--tripinfo-output`` file with
``write-unfinished`` (:func:`parse_tripinfo`; needed for the emissions device's per-vehicle
CO2). Both give the same numbers. :func:`summarize` turns any list of
records into the episode metrics, and :func:`summarize_by` splits them by a per-vehicle
group function — e.g. GLOSA-equipped vs. not:
``summarize_by(records, lambda r: r.vehicle_id in equipped)``.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from collections.abc import Callable, Hashable, Iterable
from dataclasses import dataclass

from forl_ma.envs.tsc.measurements import NetworkCounters


@dataclass(frozen=True)
class VehicleRecord:
    """One vehicle's trip (SUMO tripinfo): times [s], CO2 [mg]."""

    vehicle_id: str
    vtype: str
    depart: float  #: departure time [s]
    arrival: float  #: arrival time [s], -1 if still driving at episode end
    duration: float  #: travel time so far [s]
    waiting_time: float  #: time spent with speed < 0.1 m/s [s]
    stops: int  #: times the vehicle came to a halt (tripinfo ``waitingCount``)
    time_loss: float  #: time lost to driving below the ideal speed [s]
    co2_mg: float | None  #: CO2 emitted [mg] (None without the emissions device)
    route_length: float  #: distance driven [m]

    @property
    def finished(self) -> bool:
        return self.arrival >= 0


def parse_tripinfo(path: str) -> list[VehicleRecord]:
    """Records of all departed vehicles in a tripinfo file (empty list if the file is empty)."""
    if not os.path.exists(path) or os.path.getsize(path) == 0:
        return []
    out: list[VehicleRecord] = []
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise RuntimeError(f"cannot read SUMO tripinfo output {path!r}: {exc}") from exc
    for ti in root.iter("tripinfo"):
        a = ti.attrib
        depart = float(a.get("depart", -1))
        if depart < 0:
            continue
        em = ti.find("emissions")
        co2 = float(em.attrib["CO2_abs"]) if em is not None and "CO2_abs" in em.attrib else None
        out.append(
            VehicleRecord(
                vehicle_id=a["id"],
                vtype=a.get("vType", ""),
                depart=depart,
                arrival=float(a.get("arrival", -1)),
                duration=float(a.get("duration", 0)),
                waiting_time=float(a.get("waitingTime", 0)),
                stops=int(float(a.get("waitingCount", 0))),
                time_loss=float(a.get("timeLoss", 0)),
                co2_mg=co2,
                route_length=float(a.get("routeLength", 0)),
            )
        )
    return out


def summarize(records: Iterable[VehicleRecord], teleports: int | None = None) -> dict[str, float]:
    """Episode metrics of ``records``.

    Keys: ``vehicles`` (departed), ``throughput`` (arrived), ``mean_waiting_time_s``
    (per vehicle), ``stops_per_vehicle``, ``total_co2_kg`` (NaN without emission records),
    ``mean_travel_time_s``, ``mean_time_loss_s``, and ``teleports`` when given.
    """
    recs = list(records)
    n = len(recs)
    co2 = [r.co2_mg for r in recs if r.co2_mg is not None]
    out = {
        "vehicles": float(n),
        "throughput": float(sum(r.finished for r in recs)),
        "mean_waiting_time_s": sum(r.waiting_time for r in recs) / n if n else 0.0,
        "stops_per_vehicle": sum(r.stops for r in recs) / n if n else 0.0,
        "total_co2_kg": (sum(co2) / 1e6) if (co2 or not n) else float("nan"),
        "mean_travel_time_s": sum(r.duration for r in recs) / n if n else 0.0,
        "mean_time_loss_s": sum(r.time_loss for r in recs) / n if n else 0.0,
    }
    if teleports is not None:
        out["teleports"] = float(teleports)
    return out


def summarize_by(
    records: Iterable[VehicleRecord], group: Callable[[VehicleRecord], Hashable]
) -> dict[Hashable, dict[str, float]]:
    """:func:`summarize` per group, ``group(record)`` naming each vehicle's group."""
    groups: dict[Hashable, list[VehicleRecord]] = {}
    for r in records:
        groups.setdefault(group(r), []).append(r)
    return {g: summarize(rs) for g, rs in groups.items()}


def running_metrics(counters: NetworkCounters) -> dict[str, float]:
    """``info["metrics"]``: the running counts since reset (network-wide, lane counters).

    Returns ``departed``, ``arrived``, ``teleports`` [vehicles], ``waiting_veh_s`` [veh·s] and
    ``co2_kg`` [kg] on the controlled incoming lanes, ``network_co2_kg`` [kg] and
    ``running_mean_waiting_s`` = waiting_veh_s / departed [s].
    """
    c = counters
    return {
        "departed": float(c.departed),
        "arrived": float(c.arrived),
        "teleports": float(c.teleports),
        "waiting_veh_s": float(c.waiting_veh_s),
        "co2_kg": c.co2_mg / 1e6,
        "network_co2_kg": c.network_co2_mg / 1e6,
        "running_mean_waiting_s": c.waiting_veh_s / c.departed if c.departed else 0.0,
    }


def counter_episode_metrics(counters: NetworkCounters) -> dict[str, float]:
    """Episode metrics without trip records (``vehicle_records=False``), from the lane counters.

    ``mean_waiting_time_s`` = halting vehicle-seconds on the controlled incoming lanes /
    vehicles inserted [s]; what the counters cannot know (stops, CO2, travel time, time loss)
    is NaN. Same keys as :func:`summarize`.
    """
    c = counters
    return {
        "vehicles": float(c.departed),
        "throughput": float(c.arrived),
        "mean_waiting_time_s": c.waiting_veh_s / c.departed if c.departed else 0.0,
        "stops_per_vehicle": float("nan"),
        "total_co2_kg": float("nan"),
        "mean_travel_time_s": float("nan"),
        "mean_time_loss_s": float("nan"),
        "teleports": float(c.teleports),
    }
