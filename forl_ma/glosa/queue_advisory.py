"""The queue-aware GLOSA advisory: a named variant beside the paper's Algorithm 1.

:func:`queue_aware_advisory` takes the same vehicle state and per-second timeline as
:func:`forl_ma.glosa.advisory` (Algorithm 1) and changes the choices that made the paper's
version add stops (see ``docs/glosa.md`` for the measurements). Each choice is one flag, so
every one can be measured alone; with every flag off the result is exactly Algorithm 1's.

- ``earliest_arrival``: the arrival second is that of the earliest arrival accelerating to
  v_max (:func:`~forl_ma.glosa.advisory.min_arrival_time`, what SUMO's ``device.glosa``
  uses), not ⌊d/v⌋ at the current speed: a slowed or still-accelerating vehicle is not
  mistaken for one that will arrive late.
- ``release_on_green``: arriving at green gives no advice (v_max) instead of Algorithm 1's
  "keep the current speed", which froze vehicles accelerating out of a queue.
- ``queue``: the vehicle cannot pass before the queue ahead of it discharges: a green run
  that starts after second 0 becomes passable ``startup_s + headway_s · queue_ahead`` s
  after its start; the green showing now, ``headway_s · queue_halting`` s from now.
- ``full_speed_arrival``: slow to a cruise speed x such that, accelerating at a_max at the
  end, the vehicle reaches the stop line at v_max when it becomes passable (SUMO's
  ``device.glosa`` manoeuvre); no advice when x would be below v_min (the vehicle stops
  anyway: crawling first only adds time) or when it is time to accelerate.
- ``known_green``: advice to slow down only towards a green that is known (the paper's
  version aims at the end of the known red when none is, which with a 3 s horizon slows
  every vehicle near a red light for nothing).

Units: m, s, m/s, m/s².
"""

from __future__ import annotations

import math

from forl_ma.glosa.advisory import STOPPED_SPEED, advisory_unchecked, earlier_green_speed, min_arrival_time

__all__ = [
    "ADVISORY_FLAGS",
    "QUEUE_HEADWAY_S",
    "QUEUE_STARTUP_S",
    "queue_aware_advisory",
    "queue_aware_target",
    "passable_timeline",
    "catches_green_faster",
    "full_speed_cruise",
]

#: the flags of :func:`queue_aware_advisory`, in the order the docs describe them
ADVISORY_FLAGS = ("earliest_arrival", "release_on_green", "queue", "full_speed_arrival", "known_green", "feasible_only")
#: discharge time per queued vehicle [s]: SUMO's device.glosa uses 0.21 s per metre of queue
#: (calibrated on drone data); at 7.5 m per vehicle (5 m + 2.5 m gap) that is 1.6 s.
QUEUE_HEADWAY_S = 1.6
#: start-up lost time of a queue at the start of green [s] (SUMO's device.glosa: 3 s).
QUEUE_STARTUP_S = 3.0
#: with ``full_speed_arrival``: aim this long [s] after the start of the first passable second
ARRIVAL_MARGIN_S = 0.5


def passable_timeline(timeline: list, queue_ahead: int, queue_halting: int, headway_s: float, startup_s: float) -> list:
    """The seconds in which a vehicle with ``queue_ahead`` vehicles ahead of it could pass.

    Args:
        timeline: per-second 0/1 list (1 green), second 0 = now.
        queue_ahead: vehicles ahead on the vehicle's lane that will stand at the next red.
        queue_halting: vehicles halting ahead now (still discharging if green shows now).
        headway_s: discharge time per queued vehicle [s].
        startup_s: start-up lost time of a queue after a red [s].

    Returns:
        A list like ``timeline`` where the first ``startup_s + headway_s · queue_ahead``
        seconds of each green run that starts after second 0, and the first ``headway_s ·
        queue_halting`` seconds of a green run showing at second 0, are 0.
    """
    out = list(timeline)
    T = len(out)
    k = 0
    while k < T:
        try:
            k = timeline.index(1, k)
        except ValueError:
            break
        try:
            end = timeline.index(0, k)
        except ValueError:
            end = T
        n = queue_halting if k == 0 else queue_ahead
        if n > 0:
            delay = headway_s * n if k == 0 else startup_s + headway_s * n
            first = min(k + math.ceil(delay - 1e-9), end)
            out[k:first] = [0] * (first - k)
        k = end
    return out


def catches_green_faster(
    speed: float, distance: float, passable: list, *, v_max: float, v_fast: float, a_max: float
) -> bool:
    """Whether the vehicle misses the green showing now at ``v_max`` but catches it at
    ``v_fast`` > v_max (SUMO's ``device.glosa`` then raises the speed factor to its
    ``max-speedfactor``, 1.1).

    Args:
        speed, distance: v [m/s], d [m].
        passable: per-second 0/1 list (second 0 = now), e.g. from :func:`passable_timeline`.
        v_max: the vehicle's allowed speed [m/s]; v_fast: the raised one [m/s].
        a_max: acceleration [m/s²].
    """
    if not passable or passable[0] != 1 or v_fast <= v_max:
        return False
    try:
        end = passable.index(0)
    except ValueError:
        return False  # green to the end of what is known: nothing to catch
    if min_arrival_time(speed, distance, v_max, a_max) < end:
        return False
    return min_arrival_time(speed, distance, v_fast, a_max) < end


def full_speed_cruise(distance: float, tau: float, v_max: float, a_max: float) -> float | None:
    """Cruise speed x [m/s] such that cruising at x and then accelerating at ``a_max`` up to
    ``v_max`` covers ``distance`` [m] in exactly ``tau`` [s], arriving at v_max:
    d = x·τ + (v_max − x)²/(2·a_max), the smaller root in y = v_max − x of
    y²/(2a) − y·τ + (v_max·τ − d) = 0. None when there is none with 0 ≤ x ≤ v_max (the
    acceleration alone takes longer than τ)."""
    a, w, t, d = a_max, v_max, tau, distance
    disc = a * a * t * t - 2.0 * a * (w * t - d)
    if disc < 0.0:
        return None
    y = a * t - math.sqrt(disc)
    x = w - y
    if not 0.0 <= x <= w + 1e-9:
        return None
    return min(x, w)


def queue_aware_advisory(
    speed: float,
    distance: float,
    timeline: list,
    *,
    v_min: float,
    v_max: float,
    a_max: float,
    horizon: float,
    queue_ahead: int = 0,
    queue_halting: int = 0,
    earliest_arrival: bool = True,
    release_on_green: bool = True,
    queue: bool = True,
    full_speed_arrival: bool = True,
    known_green: bool = True,
    feasible_only: bool = True,
    headway_s: float = QUEUE_HEADWAY_S,
    startup_s: float = QUEUE_STARTUP_S,
) -> float:
    """Target speed [m/s] of the queue-aware variant (see the module docstring).

    Args:
        speed: current speed v [m/s], ≥ 0.
        distance: distance d [m] to the stop line, ≥ 0.
        timeline: per-second 0/1 list of the vehicle's link (1 green), second 0 = now; only
            the delivered seconds (may be empty).
        v_min, v_max, a_max, horizon: as in :func:`forl_ma.glosa.advisory` (Algorithm 1).
        queue_ahead: vehicles ahead of this one on the lane that leads to its link.
        queue_halting: of them, the ones halting now.
        earliest_arrival, release_on_green, queue, full_speed_arrival, known_green: the
            choices of the module docstring; all False gives Algorithm 1 exactly.
        headway_s, startup_s: queue discharge per vehicle and start-up lost time [s].

    Returns:
        The advised speed [m/s]; ``v_max`` means no advice. Inputs are not validated (the
        fleet's hot loop; the same ranges as :func:`forl_ma.glosa.advisory_unchecked`).
    """
    if not (earliest_arrival or release_on_green or queue or full_speed_arrival or known_green or feasible_only):
        return advisory_unchecked(speed, distance, timeline, v_min=v_min, v_max=v_max, a_max=a_max, horizon=horizon)
    if queue:
        tl = passable_timeline(list(timeline), queue_ahead, queue_halting, headway_s, startup_s)
    else:
        tl = timeline if isinstance(timeline, list) else list(timeline)
    return queue_aware_target(
        speed, distance, tl, v_min, v_max, a_max, horizon,
        earliest_arrival, release_on_green, full_speed_arrival, known_green, feasible_only,
    )  # fmt: skip


def queue_aware_target(
    v: float,
    d: float,
    tl: list,
    v_min: float,
    v_max: float,
    a_max: float,
    horizon: float,
    earliest_arrival: bool,
    release_on_green: bool,
    full_speed_arrival: bool,
    known_green: bool,
    feasible_only: bool,
) -> float:
    """:func:`queue_aware_advisory` on a timeline that already holds the queue (a list from
    :func:`passable_timeline`, or the link's own when nothing is queued ahead), with
    positional arguments: the fleet's per-vehicle call. Same units and result."""
    if not (earliest_arrival or release_on_green or full_speed_arrival or known_green or feasible_only):
        return advisory_unchecked(v, d, tl, v_min=v_min, v_max=v_max, a_max=a_max, horizon=horizon)
    T = len(tl)
    if v < STOPPED_SPEED:
        return v_max
    tau_min = min_arrival_time(v, d, v_max, a_max)
    q = tau_min if earliest_arrival else d / v
    if not q < T:
        return v_max
    t_arr = math.floor(q)
    if t_arr > horizon:
        return v_max
    if not earliest_arrival:  # Algorithm 1's earlier greens (τ_min is the earliest: none then)
        earlier = earlier_green_speed(v, d, tl, tau_min, t_arr, v_max, a_max)
        if earlier is not None:
            return earlier
    if tl[t_arr] == 1:
        return v_max if release_on_green else float(min(v, v_max))
    try:
        j = tl.index(1, t_arr + 1)
    except ValueError:
        if known_green:
            return v_max
        j = T
    if full_speed_arrival:
        tau = j + ARRIVAL_MARGIN_S
        x = full_speed_cruise(d, tau, v_max, a_max)
        if x is None or tau - (v_max - x) / a_max < 1.0:
            # the acceleration to v_max starts within the second: accelerate at a_max
            return float(min(v_max, v + a_max))
    else:
        x = d / j
    if x < v_min and feasible_only:
        return v_max
    return float(min(max(x, v_min), v_max))
