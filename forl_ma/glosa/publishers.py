"""What a light that is not a FoRL agent publishes on the GLOSA channel (paper appendix A.2.1).

Receivers know only what was delivered: a PPO light publishes its current action (one
decision step, 3 s), a fixed-time light its upcoming plan, a light SUMO runs itself its known
plan. FoRL lights are published by the FoRL wrapper (``FoRLWrapper(..., channel=...)``) before
each ``env.step``; the publishers here run inside the env, in the step listener of the first
simulated second after each decision (``now = t_d + 1``), and only for lights whose kind says
so (:data:`forl_ma.glosa.config.PUBLISHER_KINDS`).

- :class:`RecordingChannel`: a :class:`~forl_ma.channels.Channel` that remembers, per sender,
  the newest ``message.time`` published (so ``"auto"`` publishers stay silent for lights the
  FoRL wrapper announces).
- :class:`CurrentActionPublisher` (``"current"``): ``Forecast(tls, t_d, Δ, [green])``, L = 1.
- :class:`AutoPublisher` (``"auto"``, a light the env drives): the fixed-time plan once the
  light has followed it for a whole cycle (a ``FixedTimeController`` light), else the
  current action.
- :class:`FixedTimePublisher` (``"fixed_time"``): ``Forecast(tls, t_d, Δ, [g(t_d + kΔ) for k <
  K])`` with g = ``TrafficSignal.fixed_time_green`` — exactly what ``FixedTimeController``
  will choose, K = one cycle by default.
- :class:`SumoProgramPlan` (``"program"``): not a message: the receiver reads SUMO's program
  of a light it runs (``sumo_programs``), the static cycle with SUMO's offset
  (:func:`~forl_ma.channels.program_timeline`), or an actuated light's current phase until
  SUMO's announced next switch (it may still be extended: nothing beyond it is claimed).
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

from forl_ma.channels import Channel, DeliveryStage, Forecast
from forl_ma.glosa.spat import SpatTimeline, program_timeline

__all__ = [
    "RecordingChannel",
    "Publisher",
    "CurrentActionPublisher",
    "FixedTimePublisher",
    "AutoPublisher",
    "SumoProgramPlan",
    "last_decision_time",
]

_EPS = 1e-9


class RecordingChannel(Channel):
    """A :class:`Channel` that records the newest published ``message.time`` per sender
    (:attr:`last_published`, cleared by :meth:`reset`)."""

    def __init__(self, delivery: DeliveryStage | Iterable[DeliveryStage] | None = None, *, senders=None):
        super().__init__(delivery, senders=senders)
        self.last_published: dict[str, float] = {}

    def publish(self, message: Forecast) -> int:
        n = super().publish(message)
        old = self.last_published.get(message.sender)
        if old is None or message.time > old:
            self.last_published[message.sender] = message.time
        return n

    def published_since(self, sender: str, t: float) -> bool:
        """Whether a message from ``sender`` stamped ``>= t`` [s] was published."""
        last = self.last_published.get(sender)
        return last is not None and last >= t - _EPS

    def reset(self, seed: int | None = None, *, clear_subscriptions: bool = False) -> None:
        super().reset(seed, clear_subscriptions=clear_subscriptions)
        self.last_published = {}


def last_decision_time(now: float, start: float, step: float) -> float | None:
    """Time [s] of the newest decision taken by ``now`` when decisions are taken at
    ``start + k·step`` (k ≥ 0) *after* the step listener of that second ran (so at
    ``now = start + k·step`` the decision of ``now`` is not taken yet). None before the first."""
    if now <= start + _EPS:
        return None
    k = math.ceil((now - start) / step - _EPS) - 1
    return start + k * step


class Publisher:
    """Base class: ``maybe_publish(env, channel, t_d)`` publishes for one light at most once
    per decision time ``t_d`` [s]."""

    def __init__(self, tls_id: str, signal, auto: bool = False):
        self.tls_id = tls_id
        self.signal = signal
        #: stay silent when another publisher (the FoRL wrapper) already announced t_d.
        self.auto = bool(auto)
        self.published = 0
        self._last: float | None = None

    def reset(self) -> None:
        self._last = None

    def actions(self, env, t_d: float) -> list[int]:  # pragma: no cover - abstract
        raise NotImplementedError

    def maybe_publish(self, env, channel: RecordingChannel, t_d: float) -> bool:
        if self._last is not None and t_d <= self._last + _EPS:
            return False
        self._last = t_d
        if self.auto and channel.published_since(self.tls_id, t_d):
            return False
        channel.publish(Forecast(self.tls_id, t_d, float(self.signal.delta_t), self.actions(env, t_d)))
        self.published += 1
        return True


class CurrentActionPublisher(Publisher):
    """A PPO / scripted light: its action in force since ``t_d`` (L = 1, one decision step)."""

    def actions(self, env, t_d: float) -> list[int]:
        return [int(self.signal.green)]


class FixedTimePublisher(Publisher):
    """A light driven by ``FixedTimeController``: the next ``steps`` decisions of its plan
    (default: one cycle of the network's fixed program, rounded up to whole steps)."""

    def __init__(self, tls_id: str, signal, steps: int | None = None, auto: bool = False):
        super().__init__(tls_id, signal, auto)
        if steps is None:
            cycle = sum(p.duration for p in signal.fixed_program)
            steps = max(1, math.ceil(cycle / signal.delta_t - _EPS))
        self.steps = int(steps)

    def actions(self, env, t_d: float) -> list[int]:
        dt = self.signal.delta_t
        return [int(self.signal.fixed_time_green(t_d + k * dt)) for k in range(self.steps)]


class AutoPublisher(FixedTimePublisher):
    """``"auto"`` for a light the env drives (no one else announced it): its fixed-time plan
    once the light has followed that plan (``TrafficSignal.fixed_time_green``) at every
    decision for a whole cycle this episode — a light driven by ``FixedTimeController`` —
    and its current action (L = 1, like :class:`CurrentActionPublisher`) otherwise. One
    decision off the plan falls back to the current action until another whole cycle of
    agreement."""

    def __init__(self, tls_id: str, signal, steps: int | None = None):
        super().__init__(tls_id, signal, steps=steps, auto=True)
        cycle = sum(p.duration for p in signal.fixed_program)
        self.cycle_steps = max(1, math.ceil(cycle / signal.delta_t - _EPS))
        self._agree = 0

    def reset(self) -> None:
        super().reset()
        self._agree = 0

    def actions(self, env, t_d: float) -> list[int]:
        green = int(self.signal.green)
        self._agree = self._agree + 1 if green == int(self.signal.fixed_time_green(t_d)) else 0
        if self._agree > self.cycle_steps:
            return super().actions(env, t_d)
        return [green]

    def maybe_publish(self, env, channel: RecordingChannel, t_d: float) -> bool:
        if self._last is not None and t_d <= self._last + _EPS:
            return False
        if channel.published_since(self.tls_id, t_d):  # the FoRL wrapper announces this light
            self._last = t_d
            return False
        return super().maybe_publish(env, channel, t_d)


class SumoProgramPlan:
    """Receiver-side plan of a light SUMO runs itself (``sumo_programs={tls: kind}``).

    ``timeline(conn, now)`` → :class:`~forl_ma.channels.SpatTimeline` from ``now`` on, cached
    per ``now``: ``"static"``: ``seconds`` s of the cyclic program with the offset read from
    SUMO once per episode (phase index and next switch); ``"actuated"``: the current phase
    until ``getNextSwitch``.
    """

    def __init__(self, tls_id: str, kind: str, link_lanes, seconds: int = 120):
        if kind not in ("static", "actuated"):
            raise ValueError(f"SumoProgramPlan kind must be 'static' or 'actuated', got {kind!r}")
        self.tls_id, self.kind = tls_id, kind
        self.link_lanes = tuple(link_lanes) if link_lanes is not None else None
        self.seconds = int(seconds)
        self.reset()

    def reset(self) -> None:
        self._phases: list[tuple[str, float]] | None = None
        self._offset = 0.0
        self._cache: tuple[float, SpatTimeline] | None = None
        #: second of the cycle [s] of the last timeline when it was cut from the cyclic
        #: window (the same second of every cycle gives the same timeline), else None
        self.cycle_second: int | None = None

    def _read_static(self, conn, now: float) -> None:
        tl = conn.trafficlight
        pid = tl.getProgram(self.tls_id)
        logic = next((lg for lg in tl.getAllProgramLogics(self.tls_id) if lg.programID == pid), None)
        if logic is None:
            raise RuntimeError(f"light {self.tls_id!r}: SUMO has no program {pid!r}")
        self._phases = [(p.state, float(p.duration)) for p in logic.phases]
        idx = int(tl.getPhase(self.tls_id))
        remaining = float(tl.getNextSwitch(self.tls_id)) - now
        pos = sum(d for _, d in self._phases[:idx]) + self._phases[idx][1] - remaining
        self._offset = now - pos

    def timeline(self, conn, now: float) -> SpatTimeline:
        now = float(now)
        if self._cache is not None and self._cache[0] == now:
            return self._cache[1]
        if self.kind == "static":
            if self._phases is None:
                self._read_static(conn, now)
                cycle = sum(d for _, d in self._phases)
                self._cycle = cycle if float(cycle).is_integer() and cycle > 0 else None
                if self._cycle is not None:  # one window of cycle + seconds, sliced per second
                    self._window = program_timeline(
                        self._phases, now=self._offset, seconds=int(cycle) + self.seconds, offset=self._offset
                    ).links
            k = (now - self._offset) % self._cycle if self._cycle is not None else None
            if k is not None and abs(k - round(k)) < 1e-9:
                k = int(round(k)) % int(self._cycle)
                out = SpatTimeline(now, self._window[:, k : k + self.seconds], self.link_lanes)
                self.cycle_second = k
            else:
                self.cycle_second = None
                out = program_timeline(
                    self._phases, now=now, seconds=self.seconds, offset=self._offset, link_lanes=self.link_lanes
                )
        else:
            self.cycle_second = None
            tl = conn.trafficlight
            remaining = max(0.0, float(tl.getNextSwitch(self.tls_id)) - now)
            state = tl.getRedYellowGreenState(self.tls_id)
            if remaining <= 0.0:
                out = SpatTimeline(now, _empty(len(state)), self.link_lanes)
            else:
                out = program_timeline(
                    [(state, remaining)],
                    now=now,
                    seconds=self.seconds,
                    offset=now,
                    cyclic=False,
                    link_lanes=self.link_lanes,
                )
        self._cache = (now, out)
        return out


def _empty(n: int) -> np.ndarray:
    a = np.zeros((n, 0), dtype=np.int8)
    a.setflags(write=False)
    return a
