"""GLOSA: Green Light Optimal Speed Advisory from delivered signal timelines (paper A.2.1).

- :func:`advisory` ``(speed [m/s], distance [m], timeline (T,) of 0/1 per second, *, v_min,
  v_max [m/s], a_max [m/s²], horizon [s]) -> float [m/s]``: Algorithm 1 as a pure function.
- :func:`min_arrival_time`: earliest arrival [s] under the acceleration limit (the feasibility
  test of earlier greens).

Timelines come from :mod:`forl_ma.channels.spat`. The fleet that applies the advice to
equipped SUMO vehicles lives beside the traffic env (a later module of this package).
"""

from forl_ma.glosa.advisory import STOPPED_SPEED, advisory, min_arrival_time

__all__ = ["advisory", "min_arrival_time", "STOPPED_SPEED"]
