"""Headless top-down rendering of a traffic-signal env (``render_mode="rgb_array"``).

SUMO draws only through sumo-gui, which needs a display; this renderer draws the network's
lanes from the ``.net.xml`` (sumolib shapes, read once), every vehicle as a dot coloured by its
speed [m/s], and a bar at the end of each controlled incoming lane in the colour its signal
shows (green / yellow / red). It costs per-vehicle position calls, so it is meant for looking
at a run, not for training.
"""

from __future__ import annotations

from typing import Any

import numpy as np

SIGNAL_COLOURS = {
    "G": "#1a9850",
    "g": "#66bd63",
    "y": "#fee08b",
    "Y": "#fee08b",
    "r": "#d73027",
    "s": "#d73027",
    "u": "#fdae61",
    "o": "#bbbbbb",
    "O": "#bbbbbb",
}


class TopDownRenderer:
    """Draw lanes, vehicles and signal states to an RGB array of shape (H, W, 3) uint8.

    Args:
        net: the sumolib network. size_px: image width and height in pixels.
        around_signals_m: show only this many metres around the controlled stop lines
            (None: the whole network).
    """

    def __init__(self, net: Any, size_px: int = 600, around_signals_m: float | None = 150.0):
        self.size_px = size_px
        self.lane_shapes = [
            np.asarray(lane.getShape())
            for edge in net.getEdges()
            if not edge.getID().startswith(":")
            for lane in edge.getLanes()
        ]
        self.lane_end = {
            lane.getID(): np.asarray(lane.getShape()[-2:]) for edge in net.getEdges() for lane in edge.getLanes()
        }
        (xmin, ymin), (xmax, ymax) = net.getBBoxXY()
        pad = 5.0
        self.xlim, self.ylim = (xmin - pad, xmax + pad), (ymin - pad, ymax + pad)
        self.around_signals_m = around_signals_m
        self._zoomed = False

    def _zoom(self, signals: dict) -> None:
        """Limit the view to ``around_signals_m`` around the controlled stop lines (once)."""
        self._zoomed = True
        ends = [self.lane_end[lane][-1] for s in signals.values() for lane in s.link_lanes if lane in self.lane_end]
        if self.around_signals_m is None or not ends:
            return
        pts, r = np.asarray(ends), self.around_signals_m
        x0, y0 = pts.min(axis=0) - r
        x1, y1 = pts.max(axis=0) + r
        self.xlim = (max(self.xlim[0], x0), min(self.xlim[1], x1))
        self.ylim = (max(self.ylim[0], y0), min(self.ylim[1], y1))

    def render(self, conn: Any, signals: dict, max_speed: float = 15.0) -> np.ndarray:
        if not self._zoomed:
            self._zoom(signals)
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.collections import LineCollection
        from matplotlib.figure import Figure

        fig = Figure(figsize=(self.size_px / 100, self.size_px / 100), dpi=100)
        canvas = FigureCanvasAgg(fig)
        ax = fig.add_axes([0, 0, 1, 1])
        ax.set_xlim(*self.xlim)
        ax.set_ylim(*self.ylim)
        ax.set_aspect("equal")
        ax.axis("off")
        ax.add_collection(LineCollection(self.lane_shapes, colors="#999999", linewidths=1.0))
        for tls, signal in signals.items():
            state = conn.trafficlight.getRedYellowGreenState(tls)
            for index, lane in enumerate(signal.link_lanes):
                if lane is None or index >= len(state) or lane not in self.lane_end:
                    continue
                (x0, y0), (x1, y1) = self.lane_end[lane]
                ax.plot(
                    [x0 + 0.85 * (x1 - x0), x1],
                    [y0 + 0.85 * (y1 - y0), y1],
                    color=SIGNAL_COLOURS.get(state[index], "black"),
                    linewidth=3,
                    solid_capstyle="butt",
                )
        ids = conn.vehicle.getIDList()
        if ids:
            pos = np.array([conn.vehicle.getPosition(v) for v in ids])
            speed = np.array([conn.vehicle.getSpeed(v) for v in ids])
            ax.scatter(pos[:, 0], pos[:, 1], c=speed, cmap="viridis", vmin=0.0, vmax=max_speed, s=12, zorder=3)
        ax.text(
            0.01,
            0.99,
            f"t = {conn.simulation.getTime():.0f} s   vehicles {len(ids)}",
            transform=ax.transAxes,
            va="top",
            fontsize=9,
        )
        canvas.draw()
        return np.asarray(canvas.buffer_rgba())[..., :3].copy()
