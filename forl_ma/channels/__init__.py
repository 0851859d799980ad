"""Forecast channels: messages, delivery models and SPaT conversion (DESIGN.md "Data flow").

Publishers (the FoRL wrapper, scripted signal controllers) ``publish`` :class:`Forecast`
messages on a :class:`Channel`; receivers (the GLOSA fleet, coupled learners) ``subscribe`` and
read what has arrived by simulation time ``now``. The channel knows neither side.

Units and shapes:

- times and durations in simulation seconds [s];
- ``Forecast.actions``: ``(L,)`` int64 (discrete) or ``(L, d)`` float64 (continuous), the
  executed action first (paper eq. 4); ``Forecast.probabilities``: ``(L,)`` in [0, 1];
- delivery stages (:mod:`~forl_ma.channels.delivery`): :class:`Perfect`, :class:`Latency`
  [s], :class:`Loss` (probability, seeded), :class:`HorizonCap` [steps],
  :class:`ConfidenceFilter` (threshold τ on the per-step probability);
- SPaT (:mod:`~forl_ma.channels.spat`): :class:`SpatTimeline.links` ``(n_links, T)`` int8 and
  per-lane / per-link timelines ``(T,)`` int8, second 0 = the current second, 1 green /
  0 red (yellow counts as red), T = the seconds the delivered information covers;
  :class:`SignalView` keeps one receiver's newest forecast of one light and serves its
  timelines per simulation second.
"""

from forl_ma.channels.channel import Channel, UnknownParticipantError
from forl_ma.channels.delivery import (
    ConfidenceFilter,
    DeliveryStage,
    HorizonCap,
    Latency,
    Loss,
    Perfect,
)
from forl_ma.channels.message import Forecast
from forl_ma.channels.spat import (
    SignalProgram,
    SpatTimeline,
    all_red_state,
    forecast_segments,
    forecast_timeline,
    program_timeline,
    state_green,
    time_to_change,
    transition_state,
)
from forl_ma.channels.view import SignalView

__all__ = [
    "Forecast",
    "Channel",
    "UnknownParticipantError",
    "DeliveryStage",
    "Perfect",
    "Latency",
    "Loss",
    "HorizonCap",
    "ConfidenceFilter",
    "SignalProgram",
    "SpatTimeline",
    "state_green",
    "transition_state",
    "all_red_state",
    "forecast_segments",
    "forecast_timeline",
    "program_timeline",
    "time_to_change",
    "SignalView",
]
