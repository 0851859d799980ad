"""Vehicles SUMO has not inserted: the insertion backlog and the empty-episode warning.

The episode metrics count only vehicles that entered the network, so a light that blocks its
approaches back to the network's entries can look *better*: the vehicles that could not be
inserted never wait on a lane. :class:`InsertionBacklog` reports them: SUMO's pending
vehicles (``simulation.getPendingVehicles``: departure time reached, no room to insert them
yet), read at every decision.

- ``info["metrics"]["insertion_backlog"]``: vehicles waiting to be inserted now;
- ``episode_metrics["insertion_backlog"]``: vehicles still waiting at the episode's end, i.e.
  due during the episode and never inserted;
- ``episode_metrics["max_insertion_backlog"]``: the largest backlog seen at a decision.

An episode that inserts no vehicle at all (the routes start after the simulated interval, e.g.
a RESCO cologne map run from second 0 instead of its ``begin_seconds=25200``) reports 0.0 s
waiting; :func:`warn_if_no_vehicles` says so with an :class:`EmptyEpisodeWarning`.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from typing import Any

__all__ = ["EmptyEpisodeWarning", "InsertionBacklog", "warn_if_no_vehicles"]


class EmptyEpisodeWarning(UserWarning):
    """An episode inserted no vehicle: its metrics (0.0 s waiting) describe no traffic."""


class InsertionBacklog:
    """SUMO's pending vehicles (due to depart, not yet inserted), sampled at each decision."""

    __slots__ = ("now", "peak")

    def __init__(self) -> None:
        self.now = 0  #: vehicles waiting to be inserted at the last sample
        self.peak = 0  #: the largest sample since :meth:`reset`

    def reset(self) -> None:
        """Forget the last episode (call when a simulation starts)."""
        self.now = self.peak = 0

    def sample(self, conn: Any) -> int:
        """Read the backlog of the running simulation ``conn`` (libsumo or a traci connection).

        Returns:
            The number of vehicles waiting to be inserted [vehicles].
        """
        self.now = len(conn.simulation.getPendingVehicles())
        self.peak = max(self.peak, self.now)
        return self.now

    def running(self) -> dict[str, float]:
        """``{"insertion_backlog": vehicles waiting now}`` (for ``info["metrics"]``)."""
        return {"insertion_backlog": float(self.now)}

    def episode(self) -> dict[str, float]:
        """``insertion_backlog`` (never inserted by the episode's end) and
        ``max_insertion_backlog`` [vehicles] (for the episode metrics)."""
        return {"insertion_backlog": float(self.now), "max_insertion_backlog": float(self.peak)}


def warn_if_no_vehicles(metrics: Mapping[str, float], *, route_file: str, begin_seconds: int, end_time: float) -> bool:
    """Warn (:class:`EmptyEpisodeWarning`) when an episode inserted no vehicle.

    Args:
        metrics: the episode metrics (``vehicles``: inserted vehicles; ``insertion_backlog``).
        route_file: the routes SUMO read (named in the message).
        begin_seconds, end_time: the simulated interval [s].

    Returns:
        Whether it warned.
    """
    if metrics.get("vehicles", 0.0) > 0:
        return False
    backlog = int(metrics.get("insertion_backlog", 0.0))
    if backlog:
        why = f"{backlog} vehicles were due but none could be inserted (blocked entries)"
    else:
        why = (
            "no vehicle of the routes departs in the simulated interval: if the routes start later "
            "(RESCO's cologne maps at 25200 s, ingolstadt at 57600 s) set begin_seconds, or use "
            'tsc_v0.parallel_env(scenario="resco_...")'
        )
    warnings.warn(
        f"the episode from {begin_seconds} s to {end_time:g} s inserted no vehicle, so its metrics "
        f"(0.0 s waiting) describe no traffic; {why}. Routes: {route_file}",
        EmptyEpisodeWarning,
        stacklevel=4,  # the caller of env.step
    )
    return True
