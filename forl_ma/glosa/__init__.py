"""GLOSA: Green Light Optimal Speed Advisory from delivered signal timelines (paper A.2.1).

- :func:`advisory` ``(speed [m/s], distance [m], timeline (T,) of 0/1 per second, *, v_min,
  v_max [m/s], a_max [m/s²], horizon [s]) -> float [m/s]``: Algorithm 1 as a pure function.
- :func:`queue_aware_advisory` (:mod:`~forl_ma.glosa.queue_advisory`): the library's default
  variant beside Algorithm 1 (queue-aware arrival, release on green, known greens only);
  ``GlosaConfig(advisory="paper" | "queue_aware" | [components])`` picks one (see
  ``docs/glosa.md``).
- :func:`min_arrival_time`: earliest arrival [s] under the acceleration limit (the feasibility
  test of earlier greens).
- :class:`GlosaConfig` (:mod:`~forl_ma.glosa.config`): penetration, range, v_min/v_max/a_max,
  T_act, reaction to wrong forecasts, publishers, delivery (latency, loss, horizon cap, τ).
- :func:`attach_glosa` ``(env, config, channel=None) -> GlosaSystem``
  (:mod:`~forl_ma.glosa.attach`): on a traffic env, through its step/reset hooks, the
  publishers of non-FoRL lights (:mod:`~forl_ma.glosa.publishers`) and the
  :class:`GlosaFleet` (:mod:`~forl_ma.glosa.fleet`) reading the given channel
  (:func:`glosa_channel`); metrics split by equipped / unequipped. To build an env with GLOSA
  use ``forl_ma.envs.spec.build_env(EnvSpec(..., glosa={...}))``, which passes the same
  channel to the FoRL wrapper.
- :class:`TrajectoryRecorder`, :func:`plot_time_space` (:mod:`~forl_ma.glosa.trajectories`):
  Figure-5-style time-space plots.

Timelines come from :mod:`forl_ma.glosa.spat`.
"""

from forl_ma.glosa.advisory import STOPPED_SPEED, advisory, min_arrival_time
from forl_ma.glosa.attach import GROUPS, GlosaSystem, attach_glosa, glosa_channel
from forl_ma.glosa.config import (
    ADVISORY_COMPONENTS,
    ADVISORY_VARIANTS,
    DEFAULT_ADVISORY,
    ON_WRONG,
    PUBLISHER_KINDS,
    GlosaConfig,
)
from forl_ma.glosa.fleet import RECEIVER_ID, GlosaFleet
from forl_ma.glosa.publishers import (
    AutoPublisher,
    CurrentActionPublisher,
    FixedTimePublisher,
    Publisher,
    RecordingChannel,
    SumoProgramPlan,
    last_decision_time,
)
from forl_ma.glosa.queue_advisory import queue_aware_advisory
from forl_ma.glosa.trajectories import TrajectoryRecorder, approach_links, plot_time_space

__all__ = [
    "advisory",
    "queue_aware_advisory",
    "ADVISORY_COMPONENTS",
    "ADVISORY_VARIANTS",
    "DEFAULT_ADVISORY",
    "min_arrival_time",
    "STOPPED_SPEED",
    "GlosaConfig",
    "PUBLISHER_KINDS",
    "ON_WRONG",
    "GlosaSystem",
    "attach_glosa",
    "glosa_channel",
    "GROUPS",
    "GlosaFleet",
    "RECEIVER_ID",
    "RecordingChannel",
    "Publisher",
    "CurrentActionPublisher",
    "FixedTimePublisher",
    "AutoPublisher",
    "SumoProgramPlan",
    "last_decision_time",
    "TrajectoryRecorder",
    "plot_time_space",
    "approach_links",
]
