"""Forecast channels: messages and delivery models. Generic: no SUMO, no signal semantics.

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
"""

from forl_ma.channels.channel import Channel, OutOfWindowError, UnknownParticipantError
from forl_ma.channels.delivery import (
    ConfidenceFilter,
    DeliveryStage,
    HorizonCap,
    Latency,
    Loss,
    Perfect,
)
from forl_ma.channels.message import Forecast

__all__ = [
    "Forecast",
    "Channel",
    "OutOfWindowError",
    "UnknownParticipantError",
    "DeliveryStage",
    "Perfect",
    "Latency",
    "Loss",
    "HorizonCap",
    "ConfidenceFilter",
]
