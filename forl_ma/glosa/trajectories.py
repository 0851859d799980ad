"""Vehicle trajectories at a light for Figure-5-style time-space plots (paper section 5).

:class:`TrajectoryRecorder` is a step listener: each simulated second it records, for every
vehicle whose next light is ``tls_id`` within ``range_m`` [m], ``(t [s], vehicle, link index,
distance to the stop line [m], speed [m/s], equipped)``, and the light's state string. It
calls ``getNextTLS`` per vehicle (cheap with libsumo), so attach it only to episodes you plot.
:func:`plot_time_space` draws distance over time coloured by speed, with the link's signal
state as a red/green band at the stop line.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from forl_ma.utils.io import write_figure_atomic

__all__ = ["TrajectoryRecorder", "plot_time_space", "approach_links"]


class TrajectoryRecorder:
    """Record approach trajectories at one light (attach with ``env.add_step_listener``).

    Args:
        tls_id: the light.
        range_m: record vehicles at most this far from the stop line [m].
        glosa: optional :class:`~forl_ma.glosa.attach.GlosaSystem` (to flag equipped vehicles).
    """

    def __init__(self, tls_id: str, range_m: float = 300.0, glosa: Any = None):
        self.tls_id, self.range_m, self.glosa = tls_id, float(range_m), glosa
        self.reset()

    def reset(self) -> None:
        #: rows ``(t, vehicle_id, link_index, distance_m, speed_mps, equipped)``
        self.rows: list[tuple[float, str, int, float, float, bool]] = []
        #: ``(t, state)`` per second: the light's state during the second ending at t
        self.states: list[tuple[float, str]] = []

    def __call__(self, env) -> None:
        conn, now = env.conn, float(env.sim_time)
        veh = conn.vehicle
        equipped = self.glosa.fleet.equipped if self.glosa is not None else {}
        for vid in veh.getIDList():
            nxt = veh.getNextTLS(vid)
            if not nxt or nxt[0][0] != self.tls_id or nxt[0][2] > self.range_m:
                continue
            _, idx, dist, _ = nxt[0]
            self.rows.append(
                (now, vid, int(idx), float(dist), float(veh.getSpeed(vid)), bool(equipped.get(vid, False)))
            )
        self.states.append((now, conn.trafficlight.getRedYellowGreenState(self.tls_id)))

    def link_rows(self, links) -> list[tuple]:
        """Rows of vehicles heading for link index ``links`` (an int or a collection)."""
        links = {links} if isinstance(links, (int, np.integer)) else set(links)
        return [r for r in self.rows if r[2] in links]


def approach_links(link_lanes, approach: str) -> list[int]:
    """Link indices whose incoming lane lies on edge ``approach`` (lane ids ``edge_k``)."""
    return [i for i, lane in enumerate(link_lanes) if lane is not None and lane.rsplit("_", 1)[0] == approach]


def plot_time_space(
    recorders: dict[str, TrajectoryRecorder],
    path: str,
    link_index,
    t_window: tuple[float, float] | None = None,
    title: str = "",
    signal_link: int | None = None,
    highlight=(),
) -> str:
    """One panel per recorder: distance to the stop line [m] over time [s] of the vehicles
    heading for ``link_index`` (an int, or a collection such as every link of one approach),
    points coloured by speed [m/s] (equipped vehicles ``o``, unequipped ``x``), and the state
    of ``signal_link`` (default: ``link_index`` or its first entry) drawn at distance 0
    (green / red, yellow as orange). ``highlight``: vehicle ids drawn as numbered coloured
    lines in every panel (the same vehicles under each contender).

    Writes ``path`` (PNG, atomically: :func:`forl_ma.utils.io.write_figure_atomic`) and returns it.
    """
    import matplotlib  # optional heavy dependency: only plotting needs it

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if signal_link is None:
        signal_link = int(link_index) if isinstance(link_index, (int, np.integer)) else int(sorted(link_index)[0])
    n = len(recorders)
    fig, axes = plt.subplots(1, n, figsize=(5.0 * n, 4.0), sharey=True, squeeze=False)
    sc = None
    for ax, (name, rec) in zip(axes[0], recorders.items()):
        rows = rec.link_rows(link_index)
        if t_window is not None:
            rows = [r for r in rows if t_window[0] <= r[0] <= t_window[1]]
        if rows:
            t = np.array([r[0] for r in rows])
            d = np.array([r[3] for r in rows])
            v = np.array([r[4] for r in rows])
            eq = np.array([r[5] for r in rows])
            for mask, marker in ((eq, "o"), (~eq, "x")):
                if mask.any():
                    sc = ax.scatter(t[mask], d[mask], c=v[mask], cmap="viridis", vmin=0, vmax=14, s=4, marker=marker)
        for k, vid in enumerate(highlight):
            pts = [(r[0], r[3]) for r in rows if r[1] == vid]
            if pts:
                colour = ("red", "magenta", "darkorange")[k % 3]
                ax.plot([p[0] for p in pts], [p[1] for p in pts], color=colour, lw=1.6)
                ax.annotate(str(k + 1), pts[0], fontsize=8, color=colour, xytext=(-8, 2), textcoords="offset points")
        colours = {"G": "green", "g": "green", "y": "orange", "r": "red", "u": "orange", "s": "red"}
        for t_end, state in rec.states:
            if t_window is not None and not (t_window[0] <= t_end <= t_window[1]):
                continue
            ch = state[signal_link] if signal_link < len(state) else "r"
            ax.plot([t_end - 1.0, t_end], [0, 0], color=colours.get(ch, "grey"), linewidth=6, solid_capstyle="butt")
        ax.set_title(name)
        ax.set_xlabel("time [s]")
    axes[0][0].set_ylabel("distance to stop line [m]")
    if sc is not None:
        fig.colorbar(sc, ax=list(axes[0]), label="speed [m/s]")
    if title:
        fig.suptitle(title)
    try:
        write_figure_atomic(fig, path, dpi=110)
    finally:
        plt.close(fig)
    return path
