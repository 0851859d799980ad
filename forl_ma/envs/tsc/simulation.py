"""The SUMO process: start, step one second at a time, close; libsumo or TraCI backend.

``Simulation.conn`` is the backend API object: the ``libsumo`` module itself, or a
``traci.connection.Connection``. Both expose the same domains (``conn.vehicle``,
``conn.lane``, ``conn.trafficlight``, ``conn.simulation`` ...), so code written against
``conn`` (the env, the GLOSA fleet) runs on either backend.

libsumo embeds SUMO in this process and holds **one simulation per process**: a second
``Simulation(backend="libsumo")`` started while one is running raises
:class:`SimulationError` (use ``backend="traci"``, or one worker process per env). With
``backend="traci"`` SUMO is a child process; :meth:`Simulation.close` terminates it (and
kills it if it does not exit), also after a crash.
"""

from __future__ import annotations

import itertools
import os
import shutil
import signal
import subprocess
import weakref
from collections.abc import Sequence
from typing import Any

BACKENDS = ("libsumo", "traci")

_LIBSUMO_OWNER: weakref.ref | None = None  # the running libsumo Simulation of this process
_LABELS = itertools.count()


class SimulationError(RuntimeError):
    """SUMO could not start, or died / raised during a step. The message names the cause."""


def sumo_binary(gui: bool = False) -> str:
    """Path of the real ``sumo`` (or ``sumo-gui``) executable.

    Order: the ``eclipse-sumo`` wheel's ``bin/``, ``$SUMO_HOME/bin``, then ``PATH``. The wheel's
    console script on ``PATH`` is a Python launcher that forks the binary, so SUMO would be a
    grandchild: it is only the last resort (and :meth:`Simulation.close` also kills children).
    """
    name = "sumo-gui" if gui else "sumo"
    homes = []
    try:
        from sumo import SUMO_HOME as wheel_home  # eclipse-sumo wheel

        homes.append(wheel_home)
    except ImportError:  # pragma: no cover - depends on install
        pass
    if os.environ.get("SUMO_HOME"):
        homes.append(os.environ["SUMO_HOME"])
    for home in homes:
        path = os.path.join(home, "bin", name)
        if os.path.isfile(path) and os.access(path, os.X_OK):
            return path
    found = shutil.which(name)
    if found is None:
        raise SimulationError(f"cannot find the {name!r} binary: install eclipse-sumo or set SUMO_HOME")
    return found


def _children(pid: int) -> list[int]:
    """Direct children of ``pid`` (Linux ``/proc``; empty elsewhere)."""
    out = []
    try:
        for entry in os.listdir("/proc"):
            if entry.isdigit():
                try:
                    with open(f"/proc/{entry}/stat") as fh:
                        if int(fh.read().rsplit(")", 1)[1].split()[1]) == pid:
                            out.append(int(entry))
                except (OSError, ValueError, IndexError):
                    continue
    except OSError:
        pass
    return out


class FastAPI:
    """The few backend functions on the hot path, bound once.

    With libsumo these are the SWIG functions themselves (``libsumo._libsumo.*``): the public
    ``libsumo.lane.getLastStepVehicleIDs`` etc. are one-line Python pass-throughs to them, and
    ``libsumo.simulationStep`` additionally runs TraCI-style ``addStepListener`` listeners
    (which this package does not use; the env has its own :meth:`add_step_listener`).
    With traci they are the public connection methods.
    """

    def __init__(self, conn) -> None:
        try:
            import libsumo

            raw = libsumo._libsumo if conn is libsumo else None
        except ImportError:  # pragma: no cover
            raw = None
        if raw is not None and all(
            hasattr(raw, n)
            for n in (
                "simulation_step",
                "lane_getLastStepVehicleIDs",
                "vehicle_getLanePosition",
                "vehicle_getAcceleration",
                "lane_getLastStepVehicleNumber",
                "lane_getLastStepHaltingNumber",
                "lane_getCO2Emission",
                "edge_getCO2Emission",
                "simulation_getTime",
                "simulation_getParameter",
                "simulation_getArrivedIDList",
                "vehicle_getIDList",
                "vehicle_getTypeID",
                "vehicle_getDeparture",
                "vehicle_getParameter",
                "vehicle_getTimeLoss",
                "vehicle_getDistance",
                "vehicle_getCO2Emission",
                "vehicle_getIDCount",
                "simulation_getStartingTeleportIDList",
                "simulation_getEndingTeleportIDList",
                "simulation_getParkingStartingVehiclesIDList",
                "simulation_getParkingEndingVehiclesIDList",
                "meandata_getAttributeValues",
            )
        ):
            self.lane_halting = raw.lane_getLastStepHaltingNumber
            self.lane_co2 = raw.lane_getCO2Emission
            self.edge_co2 = raw.edge_getCO2Emission
            self.time = raw.simulation_getTime
            self.stat = raw.simulation_getParameter
            self.step = raw.simulation_step
            self.lane_vehicle_ids = raw.lane_getLastStepVehicleIDs
            self.lane_vehicle_number = raw.lane_getLastStepVehicleNumber
            self.vehicle_lane_position = raw.vehicle_getLanePosition
            self.vehicle_acceleration = raw.vehicle_getAcceleration
            # trip records (forl_ma.envs.tsc.trips)
            self.arrived_ids, self.vehicle_ids = raw.simulation_getArrivedIDList, raw.vehicle_getIDList
            self.vehicle_type, self.vehicle_departure = raw.vehicle_getTypeID, raw.vehicle_getDeparture
            self.vehicle_param, self.vehicle_time_loss = raw.vehicle_getParameter, raw.vehicle_getTimeLoss
            self.vehicle_distance = raw.vehicle_getDistance
            # network CO2 per vehicle (forl_ma.envs.tsc.measurements)
            self.vehicle_co2, self.vehicle_count = raw.vehicle_getCO2Emission, raw.vehicle_getIDCount
            self.teleport_starting = raw.simulation_getStartingTeleportIDList
            self.teleport_ending = raw.simulation_getEndingTeleportIDList
            self.parking_starting = raw.simulation_getParkingStartingVehiclesIDList
            self.parking_ending = raw.simulation_getParkingEndingVehiclesIDList
            self.meandata_values = raw.meandata_getAttributeValues
        else:
            self.step = conn.simulationStep
            self.lane_halting = conn.lane.getLastStepHaltingNumber
            self.lane_co2 = conn.lane.getCO2Emission
            self.edge_co2 = conn.edge.getCO2Emission
            self.time = conn.simulation.getTime
            self.stat = conn.simulation.getParameter
            self.lane_vehicle_ids = conn.lane.getLastStepVehicleIDs
            self.lane_vehicle_number = conn.lane.getLastStepVehicleNumber
            self.vehicle_lane_position = conn.vehicle.getLanePosition
            self.vehicle_acceleration = conn.vehicle.getAcceleration
            v = conn.vehicle
            self.arrived_ids, self.vehicle_ids = conn.simulation.getArrivedIDList, v.getIDList
            self.vehicle_type, self.vehicle_departure = v.getTypeID, v.getDeparture
            self.vehicle_param, self.vehicle_time_loss, self.vehicle_distance = (
                v.getParameter,
                v.getTimeLoss,
                v.getDistance,
            )
            self.vehicle_co2, self.vehicle_count = v.getCO2Emission, v.getIDCount
            sim = conn.simulation
            self.teleport_starting, self.teleport_ending = sim.getStartingTeleportIDList, sim.getEndingTeleportIDList
            self.parking_starting = sim.getParkingStartingVehiclesIDList
            self.parking_ending = sim.getParkingEndingVehiclesIDList
            self.meandata_values = conn.meandata.getAttributeValues


class Simulation:
    """One running SUMO simulation (a thin wrapper; knows nothing of signals or RL).

    Args:
        args: SUMO command-line options without the binary (e.g. ``["-n", net, "-r", rou]``).
        backend: ``"libsumo"`` (fast, in-process, one per process) or ``"traci"`` (child process).
        gui: Start ``sumo-gui`` (traci backend only).
    """

    def __init__(self, args: Sequence[str], backend: str = "libsumo", gui: bool = False) -> None:
        if backend not in BACKENDS:
            raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
        if gui and backend != "traci":
            raise ValueError('render_mode="human" (sumo-gui) needs backend="traci"')
        self.backend = backend
        self.conn: Any = None
        self.time = 0.0  #: simulated seconds since start
        self._process: subprocess.Popen | None = None
        self._label: str | None = None
        cmd = [sumo_binary(gui), *map(str, args)]
        if backend == "libsumo":
            self._start_libsumo(cmd)
        else:
            self._start_traci(cmd)
        self.time = float(self.conn.simulation.getTime())
        #: hot-path functions of this backend (see :class:`FastAPI`)
        self.fast = FastAPI(self.conn)

    # ---------------------------------------------------------------- start
    def _start_libsumo(self, cmd: list[str]) -> None:
        global _LIBSUMO_OWNER
        import libsumo

        owner = _LIBSUMO_OWNER() if _LIBSUMO_OWNER is not None else None
        if owner is not None and owner.conn is not None:
            raise SimulationError(
                "libsumo runs one simulation per process and one is already running here; "
                'close the other env first, use backend="traci", or run one env per worker process'
            )
        try:
            libsumo.start(cmd)
        except Exception as exc:  # libsumo raises TraCIException / FatalTraCIError
            try:
                libsumo.close()
            except Exception:
                pass
            raise SimulationError(f"SUMO failed to start ({' '.join(cmd[1:])}): {exc}") from exc
        self.conn = libsumo
        _LIBSUMO_OWNER = weakref.ref(self)

    def _start_traci(self, cmd: list[str]) -> None:
        import traci

        self._label = f"forl_ma_{os.getpid()}_{next(_LABELS)}"
        try:
            traci.start(cmd, label=self._label, stdout=subprocess.DEVNULL, numRetries=100)
        except Exception as exc:
            self._label = None
            raise SimulationError(f"SUMO failed to start ({' '.join(cmd[1:])}): {exc}") from exc
        self.conn = traci.getConnection(self._label)
        self._process = getattr(self.conn, "_process", None)

    # ---------------------------------------------------------------- run
    @property
    def running(self) -> bool:
        """Whether the simulation is open."""
        return self.conn is not None

    @property
    def pid(self) -> int | None:
        """Process id of the SUMO child (traci backend), else ``None``."""
        return self._process.pid if self._process is not None else None

    def step(self) -> None:
        """Advance exactly one simulated second. Raises :class:`SimulationError` if SUMO dies."""
        if self.conn is None:
            raise SimulationError("the simulation is closed; call reset() on the env")
        target = self.time + 1.0
        try:
            self.fast.step(target)
        except Exception as exc:
            self.close()
            raise SimulationError(f"SUMO died or raised at t={target:g} s: {exc}") from exc
        self.time = target

    def close(self) -> None:
        """Close SUMO (idempotent). With traci the child process is terminated/killed."""
        global _LIBSUMO_OWNER
        conn, self.conn = self.conn, None
        if conn is None:
            return
        if self.backend == "libsumo":
            try:
                conn.close()
            except Exception:
                pass
            if _LIBSUMO_OWNER is not None and _LIBSUMO_OWNER() is self:
                _LIBSUMO_OWNER = None
            return
        try:
            conn.close(wait=False)
        except Exception:
            try:  # connection already broken: forget it in traci's registry
                import traci.main

                traci.main._connections.pop(self._label, None)
            except Exception:
                pass
        proc, self._process = self._process, None
        if proc is not None:
            children = _children(proc.pid)
            try:
                proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(timeout=5)
            for child in children:  # a launcher's SUMO child must not outlive it
                try:
                    os.kill(child, signal.SIGKILL)
                except OSError:
                    pass

    def __del__(self) -> None:  # last resort against orphan SUMO children
        try:
            self.close()
        except Exception:
            pass
