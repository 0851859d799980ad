"""Model-based GLOSA speed advisory (paper appendix A.2.1, Algorithm 1; after Schlamp et al. 2023).

A pure function of the vehicle state and the per-second green/red timeline of its lane /
signal group (see :mod:`forl_ma.glosa.spat`). Units: m, s, m/s, m/s².
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["advisory", "advisory_unchecked", "min_arrival_time", "STOPPED_SPEED"]

#: Below this speed [m/s] a vehicle counts as stopped and gets no advice (Algorithm 1: v < 0.1).
STOPPED_SPEED = 0.1


def _number(name: str, value, *, low: float = 0.0, strict: bool = False, allow_inf: bool = False) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"advisory: {name} must be a number, got {value!r}") from exc
    if math.isnan(x) or (math.isinf(x) and not allow_inf):
        raise ValueError(f"advisory: {name} must be finite, got {value!r}")
    if x < low or (strict and x == low):
        raise ValueError(f"advisory: {name} must be {'>' if strict else '>='} {low}, got {value!r}")
    return x


def min_arrival_time(speed: float, distance: float, v_max: float, a_max: float) -> float:
    """Earliest arrival time τ_min [s] at the stop line ``distance`` [m] ahead, accelerating from
    ``speed`` [m/s] at ``a_max`` [m/s²] up to ``v_max`` [m/s] and cruising at ``v_max`` after.

    With t_a = (v_max − v) / a_max and s_a = v·t_a + a_max·t_a²/2 = (v_max² − v²) / (2·a_max):
    τ_min = (√(v² + 2·a_max·d) − v) / a_max if s_a ≥ d (still accelerating at the line), else
    t_a + (d − s_a) / v_max. A vehicle already at or above ``v_max`` gets τ_min = d / v_max.

    Where these textbook forms lose precision (cancellation in √(…) − v, overflow of
    a_max·t_a² for tiny a_max) the same quantities are evaluated in a stable form: s_a as
    (v_max − v)(v_max + v)/(2·a_max) and τ_min as 2·d / (√(v² + 2·a_max·d) + v) with the
    root as a hypot. Ordinary inputs keep the textbook forms, so published results stay
    bit-identical; any finite valid input (a_max from 1e-300 to 1e300) gives a finite τ_min.
    """
    v, d, vm, a = speed, distance, v_max, a_max
    if v >= vm:
        return d / vm
    t_a = (vm - v) / a
    s_a = v * t_a + 0.5 * a * t_a * t_a
    if not math.isfinite(s_a):
        s_a = (vm - v) / (2.0 * a) * (vm + v)
    if s_a >= d:
        root = math.sqrt(v * v + 2.0 * a * d)
        if math.isfinite(root) and root - v > 1e-6 * root:
            return (root - v) / a
        root = math.hypot(v, math.sqrt(2.0 * a) * math.sqrt(d))
        return 2.0 * d / (root + v) if root + v > 0 else 0.0
    return t_a + (d - s_a) / vm


def _cruise_speed_for(speed: float, distance: float, tau: float, a_max: float) -> float:
    """Cruise speed v̂ ≥ v such that accelerating at ``a_max`` from v to v̂ and then cruising
    covers ``distance`` in exactly ``tau`` s: the smaller root of
    d = v̂·τ − (v̂ − v)²/(2·a_max), i.e. v̂ = v + a·τ − √(a²τ² − 2a(d − vτ)).

    When a·τ − √(…) cancels (large a: a = 1e30 gave −1.1e15 m/s) or a² overflows, the same
    root is evaluated as v̂ = v + 2(d − vτ) / (τ + √(τ² − 2(d − vτ)/a)); ordinary inputs keep
    the textbook form, so published results stay bit-identical."""
    v, d, a = speed, distance, a_max
    disc = a * a * tau * tau - 2.0 * a * (d - v * tau)
    if math.isfinite(disc):
        root = math.sqrt(max(disc, 0.0))
        if a * tau - root > 1e-6 * a * tau:  # at most ~6 of 16 digits lost
            return v + a * tau - root
    gap = d - v * tau  # metres beyond what constant speed covers in τ; > 0 for an earlier green
    return v + 2.0 * gap / (tau + math.sqrt(max(tau * tau - 2.0 * gap / a, 0.0)))


def earlier_green_speed(v: float, d: float, tl, tau_min: float, t_arr: int, v_max: float, a_max: float) -> float | None:
    """Algorithm 1, step 2: the speed that reaches the stop line in the earliest green second
    before the cruise arrival ``t_arr`` that the vehicle can still reach (τ ≥ ``tau_min``).

    Args:
        v: speed [m/s]. d: distance to the stop line [m]. tl: passable timeline, 1 per green
            second from now (a list of 0/1). tau_min: earliest possible arrival [s].
        t_arr: second of the arrival at constant speed. v_max [m/s], a_max [m/s²].
    Returns:
        the advised speed [m/s], or None when no earlier green is reachable.
    """
    j_lo = max(0, math.floor(tau_min)) if tau_min < t_arr else t_arr
    if j_lo >= t_arr:
        return None
    try:
        j = tl.index(1, j_lo, t_arr)
    except ValueError:
        return None
    tau = max(float(j), tau_min)
    if tau <= tau_min:
        return v_max
    return min(v_max, _cruise_speed_for(v, d, tau, a_max))


def advisory(
    speed: float,
    distance: float,
    timeline,
    *,
    v_min: float,
    v_max: float,
    a_max: float,
    horizon: float,
) -> float:
    """Target speed [m/s] for a vehicle approaching a signal (paper Algorithm 1).

    Args:
        speed: current speed v [m/s], ≥ 0.
        distance: distance d [m] to the stop line, ≥ 0.
        timeline: 1-D sequence of 0/1 of length T: ``timeline[i]`` is the state of the
            vehicle's lane / signal group during second i from now (i = 0 the current second;
            1 green, 0 red, yellow counts as red). Only the delivered, covered seconds; may be
            empty (nothing known).
        v_min: lowest speed [m/s] the advisory may ask for when slowing down, ≥ 0.
        v_max: highest advised speed [m/s] (the speed limit), > 0, ≥ v_min.
        a_max: maximum acceleration [m/s²] assumed when checking earlier greens, > 0.
        horizon: activation horizon T_act [s], ≥ 0 (``math.inf`` for none).

    Returns:
        The advised speed v̂ [m/s]. ``v_max`` means "no restriction".

    Semantics (the choices Algorithm 1 leaves open are made here):

    1. Arrival second at constant speed: ``t_arr = floor(d / v)``. If ``v < 0.1`` (stopped),
       ``t_arr > horizon``, or ``t_arr >= T`` (the arrival second is not covered: nothing is
       known), return ``v_max``. (``t_arr < 0`` cannot occur: ``d ≥ 0`` is enforced.)
    2. *Earlier greens* (both branches): a green second j < t_arr is **feasible** if the vehicle
       can reach the stop line within it, ``τ_min < j + 1``, where τ_min is the earliest
       arrival accelerating at ``a_max`` up to ``v_max`` (:func:`min_arrival_time`). The
       **fastest feasible** option is the smallest such j. Its advice is the cruise speed that
       makes the vehicle arrive at ``τ* = max(j, τ_min)`` with an ``a_max`` acceleration
       phase: ``v_max`` when τ* = τ_min (accelerate fully), otherwise
       v̂ = v + a·τ* − √(a²τ*² − 2a(d − v·τ*)) (from d = v̂·τ* − (v̂ − v)²/(2a)), which lies in
       (v, v_max].
    3. Arrival at red (``timeline[t_arr] == 0``) without a feasible earlier green: for the next
       green second j > t_arr, ``clip(d / j, v_min, v_max)`` (arrive at the start of the
       green). If no green is known after t_arr — the red outlasts the delivered horizon —
       the advisory aims at the first second not known to be red, j = T (what a SPaT
       receiver does with a red whose ``minEndTime`` is the end of the known plan):
       ``clip(d / T, v_min, v_max)``. It slows just enough not to arrive during the known red
       and guesses nothing beyond it.
    4. Arrival at green without a feasible earlier green: ``min(v, v_max)`` (keep speed).

    Raises:
        ValueError: NaN/infinite or negative speed or distance, ``v_min > v_max``, non-positive
            ``v_max`` or ``a_max``, negative or NaN horizon, a timeline that is not 1-D or has
            values other than 0 and 1.
    """
    v = _number("speed", speed)
    d = _number("distance", distance)
    v_min = _number("v_min", v_min)
    v_max = _number("v_max", v_max, strict=True)
    a_max = _number("a_max", a_max, strict=True)
    horizon = _number("horizon", horizon, allow_inf=True)
    if v_min > v_max:
        raise ValueError(f"advisory: v_min ({v_min}) must not exceed v_max ({v_max})")
    tl = np.asarray(timeline)
    if tl.ndim != 1:
        raise ValueError(f"advisory: timeline must be 1-D (one state per second), got shape {tl.shape}")
    if tl.size and (tl.dtype.kind not in "biuf" or not np.all((tl == 0) | (tl == 1))):
        raise ValueError(f"advisory: timeline values must be 0 (red/yellow) or 1 (green), got {np.unique(tl).tolist()}")
    return advisory_unchecked(v, d, tl.astype(np.int8).tolist(), v_min=v_min, v_max=v_max, a_max=a_max, horizon=horizon)


def advisory_unchecked(
    speed: float, distance: float, timeline: list, *, v_min: float, v_max: float, a_max: float, horizon: float
) -> float:
    """:func:`advisory` without input validation, for the fleet's hot loop (one call per
    equipped vehicle and second): ``timeline`` must be a list (or tuple) of 0/1 ints and the
    numbers already valid (``speed, distance >= 0``, ``0 <= v_min <= v_max``, ``v_max,
    a_max > 0``, ``horizon >= 0``). Same result as :func:`advisory` (Algorithm 1)."""
    v, d, tl = speed, distance, timeline
    T = len(tl)

    # 1. activation (d / v may overflow to inf for huge d: nothing is known that far ahead)
    if v < STOPPED_SPEED:
        return v_max
    q = d / v
    if not q < T:
        return v_max
    t_arr = math.floor(q)
    if t_arr < 0 or t_arr > horizon:
        return v_max

    # 2. fastest feasible earlier green
    tau_min = min_arrival_time(v, d, v_max, a_max)
    earlier = earlier_green_speed(v, d, tl, tau_min, t_arr, v_max, a_max)
    if earlier is not None:
        return earlier

    if tl[t_arr] == 0:
        # 3. arrival at red: next known green, else the end of the known red
        try:
            j = tl.index(1, t_arr + 1)
        except ValueError:
            j = T
        return float(min(max(d / j, v_min), v_max))
    # 4. arrival at green
    return float(min(v, v_max))
