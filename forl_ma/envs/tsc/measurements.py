"""Reading lane data from SUMO fast: subscriptions every second, batched reads at decisions.

Per simulated second (the hot path) only *lane-level* subscriptions are read — one
``lane.getAllSubscriptionResults()`` call returns, for every incoming lane of every
signal, the number of halting vehicles (speed < 0.1 m/s) and the lane's CO2 emission
[mg/s] — plus one ``simulation`` subscription (departed / arrived / teleporting counts).
Per-vehicle values (distance to the stop line, acceleration) are read only at the decision
instants, for vehicles on the incoming lanes. No per-vehicle call happens per second.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from traci import constants as tc

_HALT = tc.LAST_STEP_VEHICLE_HALTING_NUMBER
_CO2 = tc.VAR_CO2EMISSION
_SIM_VARS = (tc.VAR_DEPARTED_VEHICLES_NUMBER, tc.VAR_ARRIVED_VEHICLES_NUMBER,
             tc.VAR_TELEPORT_STARTING_VEHICLES_NUMBER)


@dataclass
class SignalMeasurement:
    """What one signal's observation and reward functions see at a decision.

    Arrays are aligned with ``signal.incoming_lanes`` (``n_in``) or
    ``signal.outgoing_lanes`` (``n_out``).
    """

    now: float  #: simulated time of the decision [s]
    distances: list[np.ndarray]  #: per incoming lane: distance of each vehicle's front to the stop line [m]
    accelerations: list[np.ndarray]  #: per incoming lane: each vehicle's acceleration [m/s²]
    halting: np.ndarray  #: (n_in,) vehicles with speed < 0.1 m/s now
    vehicles: np.ndarray  #: (n_in,) vehicles on each incoming lane now
    outgoing_vehicles: np.ndarray  #: (n_out,) vehicles on each outgoing lane now
    waiting_veh_s: np.ndarray  #: (n_in,) Σ over the seconds of the decision interval of halting vehicles [veh·s]
    co2_mg: np.ndarray  #: (n_in,) CO2 emitted on each incoming lane during the interval [mg]
    seconds: int = 0  #: simulated seconds accumulated in ``waiting_veh_s`` / ``co2_mg``


@dataclass
class NetworkCounters:
    """Running network-wide counts since the episode start."""

    departed: int = 0
    arrived: int = 0
    teleports: int = 0
    waiting_veh_s: float = 0.0  #: Σ halting vehicles on all controlled incoming lanes [veh·s]
    co2_mg: float = 0.0  #: CO2 on all controlled incoming lanes [mg]
    extra: dict = field(default_factory=dict)


class LaneSampler:
    """Subscribes to the lanes of ``signals`` and accumulates per-second lane data."""

    def __init__(self, signals) -> None:
        self.signals = list(signals)
        lanes: list[str] = []
        for s in self.signals:
            lanes.extend(s.incoming_lanes)
        self.lanes = list(dict.fromkeys(lanes))
        self._index = {ln: i for i, ln in enumerate(self.lanes)}
        self._sig_idx = [np.array([self._index[ln] for ln in s.incoming_lanes]) for s in self.signals]
        n = len(self.lanes)
        self._halt_now = np.zeros(n)
        self._wait = np.zeros(n)
        self._co2 = np.zeros(n)
        self._seconds = 0
        self.counters = NetworkCounters()
        self.conn = None

    def bind(self, conn) -> None:
        """Subscribe on a freshly started simulation and zero all accumulators."""
        self.conn = conn
        for ln in self.lanes:
            conn.lane.subscribe(ln, (_HALT, _CO2))
        conn.simulation.subscribe(_SIM_VARS)
        self._halt_now[:] = 0
        self._wait[:] = 0
        self._co2[:] = 0
        self._seconds = 0
        self.counters = NetworkCounters()

    def sample(self) -> None:
        """Read this second's subscriptions (call once after every simulated second)."""
        res = self.conn.lane.getAllSubscriptionResults()
        halt, idx = self._halt_now, self._index
        co2 = 0.0
        for ln, vals in res.items():
            i = idx.get(ln)
            if i is None:
                continue
            h = vals[_HALT]
            e = vals[_CO2]
            halt[i] = h
            co2 += e
            self._co2[i] += e
        self._wait += halt
        self._seconds += 1
        sim = self.conn.simulation.getSubscriptionResults()
        c = self.counters
        c.departed += sim[_SIM_VARS[0]]
        c.arrived += sim[_SIM_VARS[1]]
        c.teleports += sim[_SIM_VARS[2]]
        c.waiting_veh_s += float(halt.sum())
        c.co2_mg += co2

    def measure(self) -> dict[str, SignalMeasurement]:
        """Per-signal measurement at a decision instant; resets the interval accumulators."""
        conn = self.conn
        lane_api, veh_api = conn.lane, conn.vehicle
        now = float(conn.simulation.getTime())
        out: dict[str, SignalMeasurement] = {}
        for s, ix in zip(self.signals, self._sig_idx):
            dists, accs, counts = [], [], np.zeros(len(ix))
            for k, ln in enumerate(s.incoming_lanes):
                ids = lane_api.getLastStepVehicleIDs(ln)
                counts[k] = len(ids)
                if ids:
                    length = s.lane_lengths[ln]
                    dists.append(np.array([length - veh_api.getLanePosition(v) for v in ids]))
                    accs.append(np.array([veh_api.getAcceleration(v) for v in ids]))
                else:
                    dists.append(np.zeros(0))
                    accs.append(np.zeros(0))
            outv = np.array([lane_api.getLastStepVehicleNumber(ln) for ln in s.outgoing_lanes], dtype=float)
            out[s.id] = SignalMeasurement(
                now=now, distances=dists, accelerations=accs,
                halting=self._halt_now[ix].copy(), vehicles=counts, outgoing_vehicles=outv,
                waiting_veh_s=self._wait[ix].copy(), co2_mg=self._co2[ix].copy(),
                seconds=self._seconds,
            )
        self._wait[:] = 0
        self._co2[:] = 0
        self._seconds = 0
        return out
