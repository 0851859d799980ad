"""Per-vehicle trip records read from SUMO's tripinfo device while the simulation runs.

SUMO's ``--tripinfo-output`` formats an XML element per vehicle and the env then parses the
file: together about a tenth of an episode's wall time on a single intersection (writing ~10 %
of SUMO's step time, parsing 15-30 ms per 3600 s episode, measured on sumo-rl's network). This
recorder gets the same numbers without a file: every vehicle carries the tripinfo device
(``--device.tripinfo.probability 1``, computed in C++), arrived vehicles stay readable for one
second (``--keep-after-arrival 1``; they are off the network, the traffic is unchanged), and
after every simulated second the vehicles that arrived in it are read (six getters each).
At the episode's end the vehicles still driving are read too, as tripinfo's
``write-unfinished`` does (``arrival = -1``, ``duration`` so far).

The records equal tripinfo's to its two printed decimals (``tests/test_tsc_trips.py`` checks
every vehicle of an episode). The emissions device's per-vehicle CO2 is not exposed to TraCI,
so ``emissions_device=True`` still goes through the tripinfo file
(:func:`forl_ma.envs.tsc.metrics.parse_tripinfo`).
"""

from __future__ import annotations

from forl_ma.envs.tsc.metrics import VehicleRecord

#: SUMO options the recorder needs
SUMO_ARGS = ("--device.tripinfo.probability", "1", "--keep-after-arrival", "1")


class TripRecorder:
    """Collects one :class:`VehicleRecord` per departed vehicle of the running episode.

    Call :meth:`bind` after SUMO started (with :data:`SUMO_ARGS`), :meth:`sample` after every
    simulated second (1 s SUMO steps), :meth:`finish` before SUMO closes.
    """

    def __init__(self) -> None:
        self.records: list[VehicleRecord] = []
        self._last: tuple[str, ...] = ()
        self.fast = None

    def bind(self, fast) -> None:
        """Attach to a freshly started simulation (its
        :class:`~forl_ma.envs.tsc.simulation.FastAPI`); forget the previous episode's records."""
        self.fast = fast
        self.records, self._last = [], ()

    def _read(self, vid: str, arrival: float, end: float) -> VehicleRecord:
        f = self.fast
        depart = f.vehicle_departure(vid)
        return VehicleRecord(
            vehicle_id=vid,
            vtype=f.vehicle_type(vid),
            depart=depart,
            arrival=arrival,
            duration=end - depart,
            waiting_time=float(f.vehicle_param(vid, "device.tripinfo.waitingTime")),
            stops=int(f.vehicle_param(vid, "device.tripinfo.waitingCount")),
            time_loss=f.vehicle_time_loss(vid),
            co2_mg=None,
            route_length=f.vehicle_distance(vid),
        )

    def sample(self, now: float) -> None:
        """Record the vehicles that arrived during the second that ended at ``now`` [s].

        SUMO (and its tripinfo output) dates an arrival at the start of that second.
        """
        arrived = self._last = self.fast.arrived_ids()
        if arrived:
            t = now - 1.0
            self.records.extend(self._read(v, t, t) for v in arrived)

    def finish(self, now: float) -> list[VehicleRecord]:
        """Add the vehicles still driving at ``now`` [s] (unfinished trips); returns all records."""
        last = set(self._last)  # kept one second after arrival: never count them as driving
        self.records.extend(self._read(v, -1.0, now) for v in self.fast.vehicle_ids() if v not in last)
        return self.records
