"""SPaT conversion: a light's delivered phase forecast (or published program) → per-second
green/red timelines per signal group (SUMO link index) and per incoming lane, as a V2I SPaT
message would carry them. Input of the GLOSA advisory (paper appendix A.2.1, Algorithm 1).

Signal states are SUMO state strings, one character per link index. What each character
means, which count as green and which as passable, and the phase-change rule (yellow, then
all-red, then the new green; a transition may span decisions) are defined once in
:mod:`forl_ma.envs.tsc.signal_rules`, which the traffic env's lights also use, so a forecast
converted here shows exactly what the env will show. A timeline value is 1 where a vehicle
may pass without stopping (:data:`~forl_ma.envs.tsc.signal_rules.PASSABLE_CHARS`: green
``G``/``g`` and "off" ``O``/``o``) and 0 otherwise (``r``, ``y``, ``u``, ``s``; Algorithm 1:
0 = red, 1 = green); any other character raises ``ValueError``. Every ``step_length`` seconds
the light chooses one of its green phases (the action is the index into
:attr:`SignalProgram.greens`); a forecast of L actions covers ``L * step_length`` seconds.

Timelines: second i covers simulation time ``[now + i, now + i + 1)`` and is 1 only if the
link is green during the *whole* second. A timeline holds exactly the seconds the delivered
information covers (``T = floor(end - now)``); nothing is padded beyond it.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from forl_ma.channels.message import Forecast
from forl_ma.envs.tsc.signal_rules import PhaseClock, Segment, passable_flags, replay_segments

__all__ = [
    "SignalProgram",
    "SpatTimeline",
    "state_green",
    "forecast_segments",
    "forecast_timeline",
    "program_timeline",
    "time_to_change",
]

_EPS = 1e-9


def state_green(state: str) -> np.ndarray:
    """Passable flags of a SUMO state string: shape ``(len(state),)`` int8, 1 green / 0 red
    (:func:`~forl_ma.envs.tsc.signal_rules.passable_flags`)."""
    if not isinstance(state, str):
        raise ValueError(f"signal state must be a non-empty string, got {state!r}")
    return np.array(passable_flags(state), dtype=np.int8)


@dataclass(frozen=True)
class SignalProgram:
    """What a receiver must know about an RL-controlled light to read its phase forecasts.

    Args:
        greens: SUMO state string of each green phase, indexed by the light's action
            (action k selects ``greens[k]``). All of one length n_links.
        yellow: yellow duration [s] inserted at a phase change, ≥ 0.
        all_red: all-red duration [s] after the yellow, ≥ 0.
        step_length: decision step [s] (3.0 for our lights), > 0. ``yellow + all_red`` may
            exceed it (the transition then spans decisions, as in the env).
        link_lanes: optional incoming lane id of each link index (SUMO
            ``trafficlight.getControlledLinks(tls)[i][0][0]``; the env's
            ``TrafficSignal.link_lanes``), length n_links, None for an unused index; needed
            for per-lane timelines.

    For the traffic env: ``SignalProgram(ts.green_phases, ts.yellow_time, ts.all_red_time,
    ts.delta_t, ts.link_lanes)`` for a ``TrafficSignal`` ``ts``.
    """

    greens: tuple[str, ...]
    yellow: float
    all_red: float = 0.0
    step_length: float = 3.0
    link_lanes: tuple[str | None, ...] | None = None

    def __post_init__(self) -> None:
        greens = (self.greens,) if isinstance(self.greens, str) else tuple(self.greens)
        if not greens:
            raise ValueError("SignalProgram.greens is empty: a light needs at least one green phase")
        n = len(greens[0])
        for g in greens:
            state_green(g)
            if len(g) != n:
                raise ValueError(f"SignalProgram.greens have different lengths: {greens}")
        object.__setattr__(self, "greens", greens)
        for name in ("yellow", "all_red", "step_length"):
            value = float(getattr(self, name))
            if not math.isfinite(value) or value < 0.0:
                raise ValueError(f"SignalProgram.{name} must be finite and >= 0 s, got {getattr(self, name)!r}")
            object.__setattr__(self, name, value)
        if self.step_length <= 0.0:
            raise ValueError(f"SignalProgram.step_length must be > 0 s, got {self.step_length}")
        if self.link_lanes is not None:
            object.__setattr__(self, "link_lanes", _check_lanes(self.link_lanes, n, "SignalProgram.link_lanes"))

    @property
    def n_links(self) -> int:
        return len(self.greens[0])

    @property
    def n_phases(self) -> int:
        return len(self.greens)


def _check_lanes(lanes, n: int, what: str) -> tuple:
    lanes = tuple(lanes)
    if len(lanes) != n:
        raise ValueError(f"{what} has {len(lanes)} entries for {n} links")
    for lane in lanes:
        if lane is not None and (not isinstance(lane, str) or not lane):
            raise ValueError(f"{what}: lane ids must be non-empty strings or None, got {lane!r}")
    return lanes


def forecast_segments(
    program: SignalProgram,
    actions: Sequence[int],
    start: float,
    previous_action: int | Sequence[int] | None,
) -> list[Segment]:
    """Signal states over the steps of a phase-action sequence (see module docstring).

    Args:
        program: the light's :class:`SignalProgram`.
        actions: green-phase indices, one per decision step, the first starting at ``start``.
        start: simulation time [s] of the first decision.
        previous_action: what was in force before ``start``:

            - an int: the green shown (or targeted) before ``start``, no transition running at
              ``start`` — exact whenever ``yellow + all_red <= step_length``;
            - a sequence of past decisions, oldest first, the last one taken at
              ``start - step_length``: the light is replayed from the oldest (taken as kept)
              so a transition still running at ``start`` is reproduced; exact when it holds at
              least ``ceil((yellow + all_red) / step_length)`` entries;
            - None (unknown): the worst case — every link red for the first
              ``yellow + all_red`` seconds (the light may be in a transition the receiver
              cannot see), then the green of ``actions[0]``.

    Returns:
        ``[(start [s], end [s], state), ...]`` from ``start`` to ``start + L * step_length``,
        contiguous, neighbours with equal states merged.
    """
    n = program.n_phases
    acts = [int(a) for a in actions]
    if previous_action is None:
        history: list[int] = []
    elif isinstance(previous_action, (int, np.integer)):
        history = [int(previous_action)]
    else:
        history = [int(a) for a in previous_action]
        if not history:
            raise ValueError("previous_action: an empty sequence; pass None for unknown")
    for a in acts + history:
        if not 0 <= a < n:
            raise ValueError(f"phase action {a} out of range: the program has {n} green phases")
    step, yl, ar = program.step_length, program.yellow, program.all_red
    if history:
        clock = PhaseClock(program.greens, yl, ar, green=history[0])
        replay = history[1:] + acts
        t0 = start - len(history[1:]) * step
    else:
        if not acts:
            return []
        unknown = [("r" * program.n_links, yl + ar)] if yl + ar > 0.0 else []
        clock = PhaseClock(program.greens, yl, ar, green=acts[0], pending=unknown)
        replay, t0 = acts, start
    segs = replay_segments(clock, replay, t0, step)
    # cut the replayed history off at ``start``
    out = [(max(a, start), b, st) for a, b, st in segs if b > start + _EPS]
    return _merge(out)


def _merge(segs: list[Segment]) -> list[Segment]:
    """Join neighbouring segments that show the same state."""
    out: list[Segment] = []
    for seg in segs:
        if out and out[-1][2] == seg[2] and abs(out[-1][1] - seg[0]) <= _EPS:
            out[-1] = (out[-1][0], seg[1], seg[2])
        else:
            out.append(seg)
    return out


def _sample(segments: list[Segment], now: float, seconds: int) -> np.ndarray:
    """(n_links, seconds) int8: 1 where the link is green during all of [now+i, now+i+1)."""
    if seconds <= 0:
        n = len(segments[0][2]) if segments else 0
        return np.zeros((n, 0), dtype=np.int8)
    starts = np.array([s[0] for s in segments])
    ends = np.array([s[1] for s in segments])
    red = 1 - np.array([passable_flags(s[2]) for s in segments], dtype=np.int32)  # (S, n_links)
    red_cum = np.vstack([np.zeros((1, red.shape[1]), np.int32), np.cumsum(red, axis=0)])
    a = now + np.arange(seconds)
    b = a + 1.0
    first = np.searchsorted(ends, a + _EPS, side="right")  # first segment ending after a
    last = np.searchsorted(starts, b - _EPS, side="left")  # one past the last starting before b
    reds = red_cum[last] - red_cum[first]  # (seconds, n_links): red segments overlapping second i
    return (reds == 0).T.astype(np.int8)


def _readonly(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class SpatTimeline:
    """Per-second green/red timeline of every link of one light, from ``start`` on.

    Attributes:
        start: simulation time [s] of second 0 (the receiver's ``now``).
        links: read-only int8 array of shape ``(n_links, T)``; ``links[i, s]`` is 1 when link
            index i is green during all of ``[start + s, start + s + 1)``. T = covered seconds.
        link_lanes: incoming lane id per link index (None for an unused index), or None.
    """

    start: float
    links: np.ndarray
    link_lanes: tuple[str, ...] | None = None

    @property
    def horizon(self) -> int:
        """Number of covered seconds T."""
        return int(self.links.shape[1])

    @property
    def n_links(self) -> int:
        return int(self.links.shape[0])

    def link(self, index: int) -> np.ndarray:
        """Timeline ``(T,)`` int8 of link ``index`` (SUMO's tlsIndex, e.g. from
        ``vehicle.getNextTLS``) — what :func:`forl_ma.glosa.advisory` consumes."""
        if not 0 <= int(index) < self.n_links:
            raise ValueError(f"link index {index} out of range: the light has {self.n_links} links")
        return self.links[int(index)]

    def lane(self, lane: str, rule: str = "all") -> np.ndarray:
        """Timeline ``(T,)`` int8 of incoming ``lane``, aggregating its links.

        ``rule="all"``: green only when every link from the lane is green (safe when the
        vehicle's turn is unknown); ``rule="any"``: green when at least one is.
        """
        if self.link_lanes is None:
            raise ValueError("this timeline has no link → lane mapping (give SignalProgram.link_lanes)")
        if not isinstance(lane, str):
            raise ValueError(f"lane must be a lane id string, got {lane!r}")
        idx = [i for i, link_lane in enumerate(self.link_lanes) if link_lane == lane]
        if not idx:
            known = sorted({link_lane for link_lane in self.link_lanes if link_lane is not None})
            raise ValueError(f"lane {lane!r} is not controlled by this light; lanes: {known}")
        rows = self.links[idx]
        if rule == "all":
            out = rows.min(axis=0)
        elif rule == "any":
            out = rows.max(axis=0)
        else:
            raise ValueError(f"lane rule must be 'all' or 'any', got {rule!r}")
        return _readonly(out.astype(np.int8))

    def lanes(self, rule: str = "all") -> dict[str, np.ndarray]:
        """``{lane: (T,) int8}`` for every controlled incoming lane."""
        if self.link_lanes is None:
            raise ValueError("this timeline has no link → lane mapping (give SignalProgram.link_lanes)")
        return {lane: self.lane(lane, rule) for lane in dict.fromkeys(self.link_lanes) if lane is not None}


def forecast_timeline(
    forecast: Forecast,
    program: SignalProgram,
    *,
    now: float,
    previous_action: int | Sequence[int] | None,
) -> SpatTimeline:
    """Timeline of what a delivered phase forecast says from ``now`` on.

    Args:
        forecast: a discrete :class:`Forecast` of green-phase indices (a PPO light: L = 1,
            3 s; a FoRL light: L steps, 3L s) with ``step_length == program.step_length``.
        program: the light's :class:`SignalProgram`.
        now: the receiver's simulation time [s], ≥ ``forecast.time``.
        previous_action: the green in force before ``forecast.time`` (e.g. ``actions[0]`` of
            the previous delivered forecast, or the env's ``info["green_phase"]``), a
            sequence of past decisions, or None if unknown (worst case); see
            :func:`forecast_segments`. :class:`~forl_ma.glosa.signal_view.SignalView` tracks it.

    Returns:
        :class:`SpatTimeline` with T = ``floor(forecast.end_time - now)`` seconds (0 for a stale
        forecast).
    """
    if not isinstance(forecast, Forecast):
        raise TypeError(f"forecast_timeline expects a Forecast, got {type(forecast).__name__}")
    if not forecast.discrete:
        raise ValueError("a phase forecast must be discrete (actions of shape (L,))")
    if abs(forecast.step_length - program.step_length) > _EPS:
        raise ValueError(
            f"forecast step_length {forecast.step_length} s differs from the program's {program.step_length} s"
        )
    now = float(now)
    if not math.isfinite(now) or now < forecast.time - _EPS:
        raise ValueError(f"now={now} must be finite and >= the forecast's time {forecast.time}")
    segs = forecast_segments(program, forecast.actions, forecast.time, previous_action)
    seconds = max(0, math.floor(forecast.end_time - now + _EPS))
    links = _sample(segs, now, seconds) if segs else np.zeros((program.n_links, 0), np.int8)
    return SpatTimeline(now, _readonly(links), program.link_lanes)


def program_timeline(
    phases: Sequence[tuple[str, float]] | Iterable[tuple[str, float]],
    *,
    now: float,
    seconds: int,
    offset: float = 0.0,
    cyclic: bool = True,
    link_lanes: Sequence[str | None] | None = None,
) -> SpatTimeline:
    """Timeline of a published static program (fixed-time light, or an actuated light's known
    remaining plan).

    Args:
        phases: ``[(state, duration [s]), ...]``, yellows and all-reds included, as in a SUMO
            ``<tlLogic>``. Durations ≥ 0, total > 0.
        now: the receiver's simulation time [s].
        seconds: how many seconds to build (≥ 0).
        offset: simulation time [s] at which ``phases[0]`` starts (a cycle start).
        cyclic: True for a fixed-time cycle repeating forever (then exactly ``seconds`` are
            returned); False for a one-shot plan covering ``[offset, offset + total)``, where
            T = ``min(seconds, floor(offset + total - now))``.
        link_lanes: optional incoming lane per link index.
    """
    phases = [(str(s), float(d)) for s, d in phases]
    if not phases:
        raise ValueError("program_timeline: phases is empty")
    n = len(phases[0][0])
    for s, d in phases:
        state_green(s)
        if len(s) != n:
            raise ValueError(f"program_timeline: states have different lengths: {[p[0] for p in phases]}")
        if not math.isfinite(d) or d < 0.0:
            raise ValueError(f"program_timeline: phase duration must be finite and >= 0 s, got {d}")
    total = sum(d for _, d in phases)
    if total <= 0.0:
        raise ValueError("program_timeline: the phases' total duration must be > 0 s")
    if isinstance(seconds, bool) or int(seconds) != seconds or seconds < 0:
        raise ValueError(f"program_timeline: seconds must be an integer >= 0, got {seconds!r}")
    seconds = int(seconds)
    now, offset = float(now), float(offset)
    if not (math.isfinite(now) and math.isfinite(offset)):
        raise ValueError(f"program_timeline: now and offset must be finite, got {now}, {offset}")
    if link_lanes is not None:
        link_lanes = _check_lanes(link_lanes, n, "program_timeline: link_lanes")
    if cyclic:
        t = offset + math.floor((now - offset) / total + _EPS) * total
        horizon_end = now + seconds
    else:
        if now < offset - _EPS:
            raise ValueError(f"program_timeline: now={now} is before the plan's start {offset}")
        t = offset
        seconds = max(0, min(seconds, math.floor(offset + total - now + _EPS)))
        horizon_end = now + seconds
    segs: list[Segment] = []
    while t < horizon_end:
        for s, d in phases:
            if d > 0.0:
                segs.append((t, t + d, s))
                t += d
        if not cyclic:
            break
    links = _sample(segs, now, seconds) if segs else np.zeros((n, 0), np.int8)
    return SpatTimeline(now, _readonly(links), link_lanes)


def time_to_change(timeline: np.ndarray) -> int | None:
    """Seconds until a 1-D timeline's state differs from its current one (``timeline[0]``).

    Returns k ≥ 1 such that ``timeline[:k]`` all equal ``timeline[0]`` and ``timeline[k]``
    differs — the SPaT "time to change" measured from the start of the current second — or
    None when no change is known (an empty timeline, or the current state lasts all T known
    seconds: it then lasts at least T s).
    """
    tl = np.asarray(timeline)
    if tl.ndim != 1:
        raise ValueError(f"time_to_change expects a 1-D timeline, got shape {tl.shape}")
    if tl.size == 0:
        return None
    diff = np.flatnonzero(tl != tl[0])
    return int(diff[0]) if diff.size else None
