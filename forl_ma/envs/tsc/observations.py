"""Observation functions: ``obs = fn(signal, measurement)`` with ``fn.space(signal)``.

Any object with the two methods of :class:`ObservationFunction` can replace the default; name
it in the env's ``observation=`` (a registered name, an import path ``"pkg.mod:name"`` or the
object itself, see :mod:`forl_ma.envs.tsc.components`). An object may also offer
``observe_all(signals, measurements) -> list[np.ndarray]`` (all lights at once, the same values
as one call per light); the env then uses it on networks with several lights.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Protocol, runtime_checkable

import numpy as np
from gymnasium import spaces

from forl_ma.envs.tsc.measurements import SignalMeasurement
from forl_ma.envs.tsc.traffic_signal import TrafficSignal

VEHICLE_SPACING_M = 7.5  #: jam spacing used for lane capacity (5 m car + 2.5 m gap)


@runtime_checkable
class ObservationFunction(Protocol):
    """What the env asks of an observation function (one instance serves every light)."""

    def space(self, signal: TrafficSignal) -> spaces.Box:
        """The observation space of ``signal`` (fixed for the env's lifetime)."""

    def __call__(self, signal: TrafficSignal, measurement: SignalMeasurement) -> np.ndarray:
        """The observation of ``signal`` at a decision, inside :meth:`space`."""


class DefaultObservation:
    """Paper observation (appendix A.2): phase, volume per approach, 10 m cell occupancy.

    Flat ``float32`` vector, all entries in [0, 1], of length
    ``n_green + 2 + n_approaches + n_incoming_lanes * n_cells``:

    - one-hot of the current green (the target green during a transition), ``n_green``;
    - ``in_transition`` (1 during yellow/all-red), 1;
    - time the green has been shown / ``time_norm_s``, clipped to 1, 1;
    - incoming volume per approach: vehicles on its incoming lanes / their jam capacity
      (Σ lane length / 7.5 m), clipped to 1, ``n_approaches`` (edge order of
      ``signal.approaches``);
    - cell occupancy (Genders & Razavi 2019): each incoming lane cut into
      ``n_cells = ceil(obs_distance_m / cell_length_m)`` cells upstream of the stop line;
      a cell is 1 if a vehicle front lies in it. Lanes shorter than ``obs_distance_m`` leave
      their far cells 0 (upstream lanes are not followed).
    """

    def __init__(self, obs_distance_m: float = 100.0, cell_length_m: float = 10.0, time_norm_s: float = 60.0) -> None:
        if obs_distance_m <= 0 or cell_length_m <= 0 or time_norm_s <= 0:
            raise ValueError("obs_distance_m, cell_length_m and time_norm_s must be > 0")
        self.obs_distance_m = float(obs_distance_m)
        self.cell_length_m = float(cell_length_m)
        self.time_norm_s = float(time_norm_s)
        self.n_cells = int(math.ceil(self.obs_distance_m / self.cell_length_m))
        self._cache: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self._batch_cache: dict[tuple[str, ...], _BatchLayout] = {}
        self._inv_cell = 1.0 / self.cell_length_m

    def size(self, signal: TrafficSignal) -> int:
        return signal.n_green + 2 + len(signal.approaches) + len(signal.incoming_lanes) * self.n_cells

    def space(self, signal: TrafficSignal) -> spaces.Box:
        return spaces.Box(0.0, 1.0, shape=(self.size(signal),), dtype=np.float32)

    def _layout(self, signal: TrafficSignal) -> tuple[np.ndarray, np.ndarray]:
        """(approach index of every incoming lane, 1 / jam capacity of every approach), cached."""
        cached = self._cache.get(signal.id)
        if cached is None:
            lane_pos = {ln: i for i, ln in enumerate(signal.incoming_lanes)}
            lane_app = np.zeros(len(signal.incoming_lanes), dtype=np.intp)
            inv_cap = np.zeros(len(signal.approaches))
            for j, lanes in enumerate(signal.approaches.values()):
                for ln in lanes:
                    lane_app[lane_pos[ln]] = j
                cap = sum(signal.lane_lengths[ln] for ln in lanes) / VEHICLE_SPACING_M
                inv_cap[j] = 1.0 / max(cap, 1.0)
            cached = self._cache[signal.id] = (lane_app, inv_cap)
        return cached

    def _batch_layout(self, signals: Sequence[TrafficSignal]) -> _BatchLayout:
        key = tuple(s.id for s in signals)
        layout = self._batch_cache.get(key)
        if layout is None:
            layout = self._batch_cache[key] = _BatchLayout(self, signals)
        return layout

    def observe_all(
        self, signals: Sequence[TrafficSignal], measurements: Sequence[SignalMeasurement]
    ) -> list[np.ndarray]:
        """The observations of all ``signals`` at once: equal, bit for bit, to
        ``[self(s, m) for s, m in zip(signals, measurements)]`` (views of one buffer)."""
        L = self._batch_layout(signals)
        buf = np.zeros(L.total, dtype=np.float32)
        norm = self.time_norm_s
        greens, trans, times = [], [], []
        for s, m in zip(signals, measurements):
            greens.append(s.green)
            trans.append(1.0 if s.in_transition else 0.0)
            t = s.time_in_green(m.now) / norm
            times.append(t if t < 1.0 else 1.0)
        buf[L.starts + np.array(greens, dtype=np.intp)] = 1.0
        buf[L.trans_pos] = trans
        buf[L.trans_pos + 1] = times
        vehicles = np.concatenate([m.vehicles for m in measurements])
        volume = np.bincount(L.lane_app, weights=vehicles, minlength=L.inv_cap.size) * L.inv_cap
        np.minimum(volume, 1.0, out=volume)
        buf[L.volume_pos] = volume
        dists = [m.vehicle_distance for m in measurements]
        if any(d.size for d in dists):
            d = np.concatenate(dists)
            lane = np.concatenate([m.vehicle_lane + off for m, off in zip(measurements, L.lane_offsets)])
            cell = (d // self.cell_length_m).astype(np.intp)
            near = cell < self.n_cells
            buf[L.cell_base[lane[near]] + cell[near]] = 1.0
        return [buf[a:b] for a, b in L.bounds]

    def __call__(self, signal: TrafficSignal, m: SignalMeasurement) -> np.ndarray:
        lane_app, inv_cap = self._layout(signal)
        n_app = inv_cap.size
        g = signal.n_green
        obs = np.zeros(g + 2 + n_app + lane_app.size * self.n_cells, dtype=np.float32)
        obs[signal.green] = 1.0
        if signal.in_transition:
            obs[g] = 1.0
        t = signal.time_in_green(m.now) / self.time_norm_s
        obs[g + 1] = t if t < 1.0 else 1.0
        k = g + 2
        volume = np.bincount(lane_app, weights=m.vehicles, minlength=n_app) * inv_cap
        np.minimum(volume, 1.0, out=volume)
        obs[k : k + n_app] = volume
        k += n_app
        d = m.vehicle_distance
        if d.size:  # d >= 0 always (a lane position never exceeds the lane length)
            cell = (d // self.cell_length_m).astype(np.intp)
            flat = m.vehicle_lane * self.n_cells + cell
            obs[k + flat[cell < self.n_cells]] = 1.0
        return obs


class _BatchLayout:
    """Where each light's entries sit in the concatenated observations of several lights
    (:meth:`DefaultObservation.observe_all`); built once per set of lights."""

    def __init__(self, fn: DefaultObservation, signals: Sequence[TrafficSignal]) -> None:
        starts: list[int] = []
        trans: list[int] = []
        vol_pos: list[int] = []
        cell_base: list[int] = []
        lane_app: list[int] = []
        inv_caps: list[np.ndarray] = []
        lane_offsets: list[int] = []
        bounds: list[tuple[int, int]] = []
        pos = n_lanes = n_app = 0
        for s in signals:
            app, inv_cap = fn._layout(s)
            g = s.n_green
            starts.append(pos)
            trans.append(pos + g)
            k = pos + g + 2
            vol_pos.extend(range(k, k + inv_cap.size))
            k += inv_cap.size
            cell_base.extend(k + i * fn.n_cells for i in range(app.size))
            lane_app.extend((app + n_app).tolist())
            inv_caps.append(inv_cap)
            lane_offsets.append(n_lanes)
            size = fn.size(s)
            bounds.append((pos, pos + size))
            pos += size
            n_lanes += app.size
            n_app += inv_cap.size
        self.total = pos
        self.starts = np.array(starts, dtype=np.intp)
        self.trans_pos = np.array(trans, dtype=np.intp)
        self.volume_pos = np.array(vol_pos, dtype=np.intp)
        self.cell_base = np.array(cell_base, dtype=np.intp)
        self.lane_app = np.array(lane_app, dtype=np.intp)
        self.inv_cap = np.concatenate(inv_caps) if inv_caps else np.zeros(0)
        self.lane_offsets = lane_offsets
        self.bounds = bounds
