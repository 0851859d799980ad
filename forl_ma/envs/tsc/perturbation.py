"""The state-perturbation test (paper section 4.3, Table 4a): vehicles that appear unexpectedly.

A share ρ of the vehicles does not enter at the start of its first edge but appears
``distance_m`` (paper: 50 m) before the stop line of the first traffic light on its route, on
the lane it will cross that stop line from (the light's controlled link the vehicle is heading
for), keeping its departure speed. The controller cannot see such a vehicle coming (the default
observation covers 100 m upstream; the intersection's approaches are 280 m long), so it must
react at its next decision; an open-loop chunk cannot.

Mechanics: a step listener of :class:`~forl_ma.envs.tsc.parallel_env.TSCParallelEnv` looks at
the vehicles that departed in each simulated second and moves the chosen ones with
``vehicle.moveTo`` right after that second (the same second they departed, before the next
decision is observed). Which vehicles are chosen is a deterministic function of the vehicle
id, the env's seed and the episode index (a hash compared with ρ), so a seed gives the same
perturbed vehicles every time. The place must be free (no vehicle within
:data:`CLEARANCE_M` before or behind it, else SUMO would register a collision and teleport the
vehicle): a chosen vehicle waits, on its way, for the first second its place is free. One with
no light ahead, that came within ``distance_m`` + :data:`CLEARANCE_M` of the light before a
place was free, or whose stop-line lane is shorter than ``distance_m`` stays where it is
(counted in :attr:`LateAppearance.skipped`): at high demand the share actually moved is
below ρ, and the env reports it.

Enable it with the env options ``perturbation_share=ρ`` (and ``perturbation_distance_m``),
e.g. ``forl-ma evaluate RUN --env-kwargs '{"perturbation_share": 0.25}'``.
"""

from __future__ import annotations

import math
import zlib
from typing import Any

__all__ = ["LateAppearance", "attach_perturbation", "check_perturbation"]

#: TraCI's ``MOVE_NORMAL`` reason for ``vehicle.moveTo``: the vehicle drives on from the new
#: place (the default, ``MOVE_AUTOMATIC``, treats a jump this long as a teleport, and SUMO then
#: puts the vehicle onto the next edge a second later)
MOVE_NORMAL = 2
#: free space a moved vehicle needs before and behind it on the stop-line lane [m]
CLEARANCE_M = 30.0


def check_perturbation(share: Any, distance_m: Any) -> None:
    """Validate the env options.

    Raises:
        ValueError: ``share`` outside [0, 1] or ``distance_m`` not > 0 [m].
    """
    for name, value in (("perturbation_share", share), ("perturbation_distance_m", distance_m)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ValueError(f"{name} must be a finite number, got {value!r}")
    if not 0.0 <= share <= 1.0:
        raise ValueError(f"perturbation_share must be in [0, 1], got {share!r}")
    if distance_m <= 0:
        raise ValueError(f"perturbation_distance_m must be > 0 m, got {distance_m!r}")


class LateAppearance:
    """Step listener moving a share of the departing vehicles to ``distance_m`` before the stop
    line of the first light on their route.

    Args:
        share: ρ ∈ [0, 1], probability that a departing vehicle is moved.
        distance_m: distance before the end of the departure lane [m] (paper: 50).
        seed: base of the per-episode choice (episode k of the env uses ``seed + k``).

    Attributes:
        moved: ``(vehicle id, lane id, position [m])`` of every vehicle moved this episode.
        departed: vehicles that departed this episode.
        skipped: chosen vehicles that could not be moved (see the module docs).
    """

    def __init__(self, share: float, distance_m: float = 50.0, seed: int = 0):
        check_perturbation(share, distance_m)
        self.share = float(share)
        self.distance_m = float(distance_m)
        self.seed = int(seed)
        self._episode = -1
        #: free space kept to the vehicles before and behind the new place [m]
        self.clearance_m = CLEARANCE_M
        self._pending: list[str] = []
        self.moved: list[tuple[str, str, float]] = []
        self.departed = 0
        self.skipped = 0

    def chosen(self, vehicle_id: str) -> bool:
        """Whether ``vehicle_id`` appears late in the current episode (a seeded hash < ρ)."""
        key = f"{self.seed + self._episode}:{vehicle_id}".encode()
        return zlib.crc32(key) / 2**32 < self.share

    def on_reset(self, env: Any) -> None:
        self._episode += 1
        self.moved, self.departed, self.skipped, self._pending = [], 0, 0, []

    def __call__(self, env: Any) -> None:
        conn = env.conn
        departed = conn.simulation.getDepartedIDList()
        self.departed += len(departed)
        self._pending.extend(vid for vid in departed if self.chosen(vid))
        if not self._pending:
            return
        present = set(conn.vehicle.getIDList())
        waiting = []
        for vid in self._pending:
            if vid not in present:
                continue
            ahead = conn.vehicle.getNextTLS(vid)  # ((tls id, link index, distance [m], state), ...)
            if not ahead or ahead[0][2] <= self.distance_m + self.clearance_m:
                self.skipped += 1  # no light ahead, or it got close before a place was free
                continue
            tls, link = ahead[0][0], ahead[0][1]
            lane = conn.trafficlight.getControlledLinks(tls)[link][0][0]  # (in lane, out lane, via lane)
            pos = conn.lane.getLength(lane) - self.distance_m
            if pos < 0:
                self.skipped += 1
                continue
            if not self._free(conn, lane, pos, conn.vehicle.getLength(vid)):
                waiting.append(vid)
                continue
            conn.vehicle.moveTo(vid, lane, pos, MOVE_NORMAL)
            self.moved.append((vid, lane, pos))
        self._pending = waiting

    def _free(self, conn: Any, lane: str, pos: float, length: float) -> bool:
        """No vehicle on ``lane`` within ``clearance_m`` of [pos − length, pos] (a vehicle put
        closer would collide or force an emergency stop, and SUMO would teleport it)."""
        for other in conn.lane.getLastStepVehicleIDs(lane):
            front = conn.vehicle.getLanePosition(other)
            back = front - conn.vehicle.getLength(other)
            if back < pos + self.clearance_m and front > pos - length - self.clearance_m:
                return False
        return True


def attach_perturbation(env: Any, share: float, distance_m: float = 50.0, seed: int = 0) -> LateAppearance:
    """Register a :class:`LateAppearance` on a traffic env (its reset and step listeners).

    Args:
        env: a :class:`~forl_ma.envs.tsc.parallel_env.TSCParallelEnv`.
        share, distance_m, seed: as :class:`LateAppearance`.
    Returns:
        the listener (also ``env.perturbation``).
    """
    listener = LateAppearance(share, distance_m, seed)
    env.add_reset_listener(listener.on_reset)
    env.add_step_listener(listener)
    env.perturbation = listener
    return listener
