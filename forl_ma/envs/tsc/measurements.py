"""Reading lane data from SUMO fast: lane-level getters every second, batched reads at decisions.

Per simulated second (the hot path) lane-level values are read, with the raw libsumo
functions (:class:`~forl_ma.envs.tsc.simulation.FastAPI`): for every incoming lane of every
signal the number of halting vehicles (speed < 0.1 m/s) and the lane's CO2 emission [mg/s]
(lane subscriptions were measured slower: libsumo builds a result dict per lane per step).
With ``waiting="meandata"`` (opt-in) the halting vehicles are not read every second: SUMO's own
``laneData`` output of the incoming lanes sums the waiting vehicle-seconds in C++ and its running
totals are read once per decision (one call for all lanes). SUMO counts a little differently:
a vehicle inserted at a standstill is not counted in its insertion second, and a vehicle
changing lanes while slower than 0.1 m/s is split between the lanes; measured over 900 s, the
totals are 0.0-0.2 % lower (2x2grid equal, single-intersection 13340 vs 13338 veh·s, grid4x4
12232 vs 12212, cologne8 14776 vs 14765), so it is not the default.
With ``co2="all"`` the network's CO2 is, each second, either the incoming lanes' total plus
every other edge's (one ``edge.getCO2Emission`` per edge, per lane where an edge is partly
incoming; junction-internal ones included), or, while the network holds fewer than half as
many vehicles as those other edges (32 or more), the sum over the vehicles on its lanes (one
``vehicle.getCO2Emission`` each, minus those teleporting or parked off the road, which are on
no lane; SUMO evaluates the emission model again for the vehicles on incoming lanes, hence
the margin). Both give the same total (SUMO's edge totals are sums over the same vehicles;
they differ only in rounding, ~1e-16 relative); on big networks the vehicles are far fewer
(cologne8: 563 other edges, ~190 vehicles). Network counts
(inserted, running, teleports) come from SUMO's cumulative ``stats.*`` parameters at decisions.
Per-vehicle values (distance to the stop line, acceleration) are read only at the decision
instants, for vehicles on the incoming lanes; the only per-vehicle call per second is the
network CO2's on networks with more edges than vehicles.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from forl_ma.envs.tsc.simulation import FastAPI

#: ``"all"``: CO2 of every lane of the network (incl. junction-internal) each second, so the
#: network total is known; ``"incoming"``: only the controlled incoming lanes (reward term);
#: ``"none"``: no CO2 read (the ``co2`` reward term is then 0).
CO2_MODES = ("all", "incoming", "none")
#: ``"exact"``: halting vehicles read on every incoming lane every second; ``"meandata"``: the
#: waiting vehicle-seconds of SUMO's ``laneData`` (``waitingTime``) of the incoming lanes, read
#: once per decision for all lanes (no per-second read; see :class:`LaneSampler`).
WAITING_MODES = ("exact", "meandata")
#: the id of the env's ``laneData`` element (``waiting="meandata"``)
WAITING_MEANDATA_ID = "forl_ma_waiting"
_EMPTY = np.zeros(0)
_EMPTY_INT = np.zeros(0, dtype=np.intp)


@dataclass
class SignalMeasurement:
    """What one signal's observation and reward functions see at a decision.

    Arrays are aligned with ``signal.incoming_lanes`` (``n_in``) or
    ``signal.outgoing_lanes`` (``n_out``).
    """

    now: float  #: simulated time of the decision [s]
    vehicle_lane: np.ndarray  #: (n_veh,) int: incoming-lane index of each vehicle on the incoming lanes
    vehicle_distance: np.ndarray  #: (n_veh,) distance of each vehicle's front to the stop line [m]
    vehicle_accel: np.ndarray  #: (n_veh,) each vehicle's acceleration in the last second [m/s²]
    halting: np.ndarray  #: (n_in,) vehicles with speed < 0.1 m/s now
    vehicles: np.ndarray  #: (n_in,) vehicles on each incoming lane now
    outgoing_vehicles: np.ndarray  #: (n_out,) vehicles on each outgoing lane now
    waiting_veh_s: np.ndarray  #: (n_in,) Σ over the seconds of the decision interval of halting vehicles [veh·s]
    co2_mg: np.ndarray  #: (n_in,) CO2 emitted on each incoming lane during the interval [mg]
    seconds: int = 0  #: simulated seconds accumulated in ``waiting_veh_s`` / ``co2_mg``


@dataclass
class NetworkCounters:
    """Running network-wide counts since the episode start."""

    departed: int = 0  #: vehicles inserted so far
    arrived: int = 0  #: inserted and no longer running
    teleports: int = 0  #: SUMO teleports so far
    waiting_veh_s: float = 0.0  #: Σ halting vehicles on all controlled incoming lanes [veh·s]
    co2_mg: float = 0.0  #: CO2 on all controlled incoming lanes [mg]
    network_co2_mg: float = 0.0  #: CO2 on every lane of the network [mg] (``co2="all"`` only)
    extra: dict = field(default_factory=dict)


def _as_slice(idx: list[int]):
    """``slice`` for contiguous indices (a view, cheaper than fancy indexing), else an array."""
    if idx and idx == list(range(idx[0], idx[0] + len(idx))):
        return slice(idx[0], idx[0] + len(idx))
    return np.array(idx, dtype=np.intp)


class LaneSampler:
    """Subscribes to the lanes of ``signals`` and accumulates per-second lane data."""

    def __init__(self, signals, co2: str = "all", waiting: str = "exact") -> None:
        if co2 not in CO2_MODES:
            raise ValueError(f"co2 must be one of {CO2_MODES}, got {co2!r}")
        if waiting not in WAITING_MODES:
            raise ValueError(f"waiting must be one of {WAITING_MODES}, got {waiting!r}")
        self.co2 = co2
        self.waiting = waiting
        self.signals = list(signals)
        lanes: list[str] = []
        for s in self.signals:
            lanes.extend(s.incoming_lanes)
        self.lanes = list(dict.fromkeys(lanes))
        self._index = {ln: i for i, ln in enumerate(self.lanes)}
        self._sig_idx = [_as_slice([self._index[ln] for ln in s.incoming_lanes]) for s in self.signals]
        self._lengths = [np.array([s.lane_lengths[ln] for ln in s.incoming_lanes]) for s in self.signals]
        self._lane_no = [np.arange(len(s.incoming_lanes)) for s in self.signals]
        # batched reads at decisions: every unique incoming lane once, each signal a slice of them
        self._lane_len_all = np.array([self._lane_length(ln) for ln in self.lanes])
        self._lane_range = np.arange(len(self.lanes))
        self._batched = [isinstance(ix, slice) for ix in self._sig_idx]
        out_lanes: list[str] = []
        for s in self.signals:
            out_lanes.extend(s.outgoing_lanes)
        self.out_lanes = list(dict.fromkeys(out_lanes))
        out_index = {ln: i for i, ln in enumerate(self.out_lanes)}
        self._out_idx = [_as_slice([out_index[ln] for ln in s.outgoing_lanes]) for s in self.signals]
        n = len(self.lanes)
        # plain lists: per-second work on tiny arrays is faster in Python than in numpy
        self._halt_now = [0.0] * n
        self._wait = [0.0] * n
        self._co2 = [0.0] * n
        self._seconds = 0
        self.counters = NetworkCounters()
        self.conn = None

    def _lane_length(self, lane: str) -> float:
        for s in self.signals:
            if lane in s.lane_lengths:
                return float(s.lane_lengths[lane])
        raise KeyError(lane)  # pragma: no cover - every lane comes from a signal

    def bind(self, conn, fast=None) -> None:
        """Prepare the reads on a freshly started simulation and zero all accumulators.

        ``fast`` is the simulation's :class:`~forl_ma.envs.tsc.simulation.FastAPI`.
        """
        self.conn = conn
        self.fast = fast if fast is not None else FastAPI(conn)
        #: vehicles off the lanes now (teleporting, parked): not part of the lanes' CO2
        self._off_lane: set[str] = set()
        self._other_edges: list[str] = []
        self._other_lanes: list[str] = []
        if self.co2 == "all":
            mine = set(self.lanes)
            by_edge: dict[str, list[str]] = {}
            for ln in conn.lane.getIDList():
                by_edge.setdefault(conn.lane.getEdgeID(ln), []).append(ln)
            for edge, lanes in by_edge.items():
                free = [ln for ln in lanes if ln not in mine]
                if len(free) == len(lanes):
                    self._other_edges.append(edge)
                else:
                    self._other_lanes.extend(free)
        #: fewer vehicles than this: the network CO2 is summed per vehicle (0: never, on small
        #: networks, where tracking the vehicles off the lanes would cost more than it saves)
        n_other = len(self._other_edges) + len(self._other_lanes)
        self._per_vehicle_below = n_other // 2 if n_other >= 32 else 0
        n = len(self.lanes)
        self._halt_now, self._wait, self._co2 = [0.0] * n, [0.0] * n, [0.0] * n
        self._seconds = 0
        self.counters = NetworkCounters()
        if self.waiting == "meandata":
            order = list(conn.meandata.getIDs(WAITING_MEANDATA_ID))
            where = {ln: i for i, ln in enumerate(order)}
            self._meandata_index = [where[ln] for ln in self.lanes]
            self._meandata_last = [0.0] * n  # SUMO's running totals at the last decision

    def sample(self) -> None:
        """Accumulate this second's lane data (call once after every simulated second)."""
        fast = self.fast
        lanes = self.lanes
        c = self.counters
        if self.waiting == "exact":
            halt = list(map(fast.lane_halting, lanes))
            self._halt_now = halt
            self._wait = list(map(float.__add__, self._wait, halt))
            c.waiting_veh_s += sum(halt)
        if self.co2 != "none":
            e = list(map(fast.lane_co2, lanes))
            self._co2 = list(map(float.__add__, self._co2, e))
            total_e = sum(e)
            c.co2_mg += total_e
            c.network_co2_mg += total_e if self.co2 == "incoming" else self._network_co2(total_e)
        self._seconds += 1

    def _network_co2(self, incoming: float) -> float:
        """CO2 [mg/s] on the network's lanes this second, given the incoming lanes' ``incoming``
        (module docstring)."""
        fast, off = self.fast, self._off_lane
        if not self._per_vehicle_below:  # (the old code's summation order: bit-identical)
            return incoming + (sum(map(fast.edge_co2, self._other_edges)) + sum(map(fast.lane_co2, self._other_lanes)))
        for gone in (fast.teleport_starting(), fast.parking_starting()):
            off.update(gone)
        for back in (fast.teleport_ending(), fast.parking_ending()):
            off.difference_update(back)
        if fast.vehicle_count() >= self._per_vehicle_below:  # (the count is cheap, the id list is not)
            return incoming + (sum(map(fast.edge_co2, self._other_edges)) + sum(map(fast.lane_co2, self._other_lanes)))
        ids = fast.vehicle_ids()
        if off:
            ids = [v for v in ids if v not in off]
        return sum(map(fast.vehicle_co2, ids))

    def measure(self) -> dict[str, SignalMeasurement]:
        """Per-signal measurement at a decision instant; resets the interval accumulators.

        Every incoming lane's vehicles are read once for all signals (one getter call per lane
        and two per vehicle), and a signal whose lanes are a contiguous run of :attr:`lanes` gets
        views of the shared arrays; a signal sharing a lane with an earlier one reads its own.
        """
        fast = self.fast
        now = fast.time()
        c, get_stat = self.counters, fast.stat
        c.departed = int(get_stat("", "stats.vehicles.inserted"))
        c.arrived = c.departed - int(get_stat("", "stats.vehicles.running"))
        c.teleports = int(get_stat("", "stats.teleports.total"))
        if self.waiting == "meandata":
            self._read_meandata_waiting()
        halt_now, wait, co2 = np.array(self._halt_now, dtype=float), np.array(self._wait), np.array(self._co2)
        lane_of, distance, accel, counts = self._read_lanes(self.lanes, self._lane_len_all, self._lane_range)
        vehicles = np.array(counts, dtype=float)
        first = np.zeros(len(counts) + 1, dtype=np.intp)
        np.cumsum(counts, out=first[1:])
        first_l = first.tolist()
        outgoing = np.array(list(map(fast.lane_vehicle_number, self.out_lanes)), dtype=float)
        out: dict[str, SignalMeasurement] = {}
        for k, s in enumerate(self.signals):
            ix = self._sig_idx[k]
            if self._batched[k]:
                a, b = first_l[ix.start], first_l[ix.stop]
                if a < b:
                    lane_idx = lane_of[a:b] - ix.start
                    v_dist, v_acc = distance[a:b], accel[a:b]
                else:
                    lane_idx, v_dist, v_acc = _EMPTY_INT, _EMPTY, _EMPTY
                v_count = vehicles[ix]
            else:  # shares a lane with an earlier signal: read for it alone
                lane_idx, v_dist, v_acc, own = self._read_lanes(s.incoming_lanes, self._lengths[k], self._lane_no[k])
                v_count = np.array(own, dtype=float)
            out[s.id] = SignalMeasurement(
                now=now,
                vehicle_lane=lane_idx,
                vehicle_distance=v_dist,
                vehicle_accel=v_acc,
                halting=halt_now[ix],
                vehicles=v_count,
                outgoing_vehicles=outgoing[self._out_idx[k]],
                waiting_veh_s=wait[ix],
                co2_mg=co2[ix],
                seconds=self._seconds,
            )
        n = len(self.lanes)
        self._wait, self._co2 = [0.0] * n, [0.0] * n
        self._seconds = 0
        return out

    def _read_meandata_waiting(self) -> None:
        """``waiting="meandata"``: this interval's waiting vehicle-seconds per lane from SUMO's
        running laneData totals, and the halting vehicles now (read now, once)."""
        fast = self.fast
        totals = fast.meandata_values(WAITING_MEANDATA_ID, "waitingTime")
        now = [totals[i] for i in self._meandata_index]
        self._wait = list(map(float.__sub__, now, self._meandata_last))
        self._meandata_last = now
        self.counters.waiting_veh_s += sum(self._wait)
        self._halt_now = list(map(fast.lane_halting, self.lanes))

    def _read_lanes(self, lanes: list[str], lengths: np.ndarray, lane_no: np.ndarray):
        """The vehicles on ``lanes`` now: (lane index of each vehicle, its distance to the stop
        line [m] from the lanes' ``lengths``, its acceleration [m/s²], vehicles per lane);
        ``lane_no`` is ``arange(len(lanes))``. One getter call per lane and two per vehicle."""
        fast = self.fast
        per_lane = list(map(fast.lane_vehicle_ids, lanes))
        counts = list(map(len, per_lane))
        ids = [v for lane_ids in per_lane for v in lane_ids]
        if not ids:
            return _EMPTY_INT, _EMPTY, _EMPTY, counts
        lane_idx = np.repeat(lane_no, counts)
        distance = lengths[lane_idx] - np.array(list(map(fast.vehicle_lane_position, ids)))
        accel = np.array(list(map(fast.vehicle_acceleration, ids)))
        return lane_idx, distance, accel, counts
