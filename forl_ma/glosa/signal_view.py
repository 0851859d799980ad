"""What one receiver knows of one light: its newest delivered phase forecast as SPaT timelines.

A :class:`SignalView` is fed the receiver's newest delivered message (e.g. from
``Channel.latest``) every simulation second and answers per-link / per-lane timelines for
``now``. It tracks the green in force before each new forecast (needed for the yellow at its
first step) from the previous delivered forecast, and caches the timeline per ``now``, so many
vehicles on one light cost one conversion per second.
"""

from __future__ import annotations

import math

import numpy as np

from forl_ma.channels.message import Forecast
from forl_ma.glosa.spat import SignalProgram, SpatTimeline, forecast_timeline

__all__ = ["SignalView"]


class SignalView:
    """Receiver-side view of one RL-controlled (or scripted, forecast-publishing) light.

    Args:
        program: the light's :class:`~forl_ma.glosa.spat.SignalProgram`.

    Usage, each simulation second::

        view.update(channel.latest("fleet", "tls0", now))
        lane_tl = view.timeline(now).link(link_index)     # (T,) int8 for forl_ma.glosa.advisory
    """

    def __init__(self, program: SignalProgram):
        if not isinstance(program, SignalProgram):
            raise TypeError(f"SignalView expects a SignalProgram, got {type(program).__name__}")
        self.program = program
        self.reset()

    def reset(self) -> None:
        """Forget everything (episode start)."""
        self.message: Forecast | None = None
        #: What was in force before ``message.time``: an int, a tuple of past decisions (oldest
        #: first), or None (unknown) — the ``previous_action`` of :func:`forecast_timeline`.
        self.previous_action: int | tuple[int, ...] | None = None
        self._recent: list[Forecast] = []  # newest last
        self._cache: tuple[float, SpatTimeline] | None = None

    @property
    def _depth(self) -> int:
        """Past decisions needed to reproduce a transition still running at a decision."""
        p = self.program
        return max(1, math.ceil((p.yellow + p.all_red) / p.step_length - 1e-9))

    def update(self, message: Forecast | None, previous_action: int | None = None) -> bool:
        """Take the newest delivered message (None: nothing new). Returns True if it replaced
        the current one.

        A message older than (or as old as) the current one is ignored. What was in force
        before the new message's ``time`` is ``previous_action`` when given (e.g. the env's
        ``info["green_phase"]``, or the state the vehicle sees), else the decisions the recent
        messages announced for the preceding steps (executed actions where they were
        delivered, forecasts where one was lost), else unknown (None: the worst case of
        :func:`~forl_ma.glosa.spat.forecast_segments`).
        """
        if message is None or message is self.message:
            return False
        if not isinstance(message, Forecast):
            raise TypeError(f"SignalView.update expects a Forecast or None, got {type(message).__name__}")
        if self.message is not None and message.time <= self.message.time:
            return False
        if previous_action is not None:
            self.previous_action = int(previous_action)
        else:
            self.previous_action = self._history_before(message.time)
        self.message = message
        self._recent = (self._recent + [message])[-(self._depth + 1) :]
        self._cache = None
        return True

    def _history_before(self, t: float) -> int | tuple[int, ...] | None:
        step = self.program.step_length
        past: list[int | None] = []
        for k in range(self._depth, 0, -1):  # oldest first
            tk = t - k * step + 1e-6 * step  # inside the step that started at t - k*step
            a = None
            for m in reversed(self._recent):  # newest message covering tk wins
                a = m.action_at(tk)
                if a is not None:
                    break
            past.append(a)
        known: list[int] = []
        for a in reversed(past):  # the longest known run ending right before t
            if a is None:
                break
            known.insert(0, int(a))
        if not known:
            return None
        return known[0] if len(known) == 1 else tuple(known)

    def timeline(self, now: float) -> SpatTimeline:
        """Timelines of every link from ``now`` on (T = 0 when nothing usable was delivered)."""
        now = float(now)
        if self._cache is not None and self._cache[0] == now:
            return self._cache[1]
        if self.message is None:
            empty = np.zeros((self.program.n_links, 0), dtype=np.int8)
            empty.setflags(write=False)
            out = SpatTimeline(now, empty, self.program.link_lanes)
        else:
            out = forecast_timeline(self.message, self.program, now=now, previous_action=self.previous_action)
        self._cache = (now, out)
        return out
