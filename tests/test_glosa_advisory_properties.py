"""Property test of the GLOSA advisory over wide input ranges (issue 12: numerics that cannot
go wrong silently): the advice is finite, never faster than v_max, never slows a vehicle below
v_min, and it means what Algorithm 1 says about the arrival second."""

from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from forl_ma.glosa import STOPPED_SPEED, advisory

WIDE = dict(allow_nan=False, allow_infinity=False)
speeds = st.one_of(st.floats(0.0, 60.0, **WIDE), st.floats(0.0, 1e300, **WIDE))
distances = st.one_of(st.floats(0.0, 2000.0, **WIDE), st.floats(0.0, 1e300, **WIDE))
accelerations = st.one_of(st.floats(0.1, 10.0, **WIDE), st.floats(1e-300, 1e300, **WIDE))
limits = st.one_of(st.floats(1.0, 60.0, **WIDE), st.floats(1e-300, 1e300, **WIDE))
horizons = st.one_of(st.just(math.inf), st.floats(0.0, 1e300, **WIDE))
# signal plans are runs of red (0) and green (1) seconds
runs = st.lists(st.tuples(st.integers(0, 1), st.integers(1, 40)), max_size=8)


def timeline_of(r):
    return [state for state, length in r for _ in range(length)]


@settings(max_examples=250, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(v=speeds, d=distances, a=accelerations, lim=st.tuples(limits, limits), horizon=horizons, r=runs)
def test_advice_is_bounded_and_keeps_the_arrival_time_semantics(v, d, a, lim, horizon, r):
    v_min, v_max = sorted(lim)
    tl = timeline_of(r)
    adv = advisory(v, d, tl, v_min=v_min, v_max=v_max, a_max=a, horizon=horizon)
    assert math.isfinite(adv)
    assert min(v, v_min) <= adv <= v_max  # below v_min only as "keep your (lower) speed"

    if v < STOPPED_SPEED or not d / v < len(tl) or math.floor(d / v) > horizon:
        assert adv == v_max  # nothing known about the arrival second: no restriction
        return
    t_arr = math.floor(d / v)
    if adv in (v_min, v_max):
        return  # clipped: only the bounds are promised
    if adv < v:
        # slowing for a red: at the advised speed the vehicle arrives at the start of the
        # first green after the red it would have hit (or at the end of the known red)
        arrival = d / adv
        j = round(arrival)
        assert arrival == pytest.approx(j, rel=1e-9)
        assert j > t_arr and all(s == 0 for s in tl[t_arr:j])
        assert j == len(tl) or tl[j] == 1
    elif adv > v:
        # speeding up for an earlier green j < t_arr: accelerating at a_max to the advice and
        # cruising arrives at the start of that green second
        t_acc = (adv - v) / a
        arrival = t_acc + (d - (adv - v) * (adv + v) / (2 * a)) / adv
        j = round(arrival)
        assert arrival == pytest.approx(j, rel=1e-6, abs=1e-6)
        assert j < t_arr and tl[j] == 1
    else:
        assert tl[t_arr] == 1  # keep speed into a green


@pytest.mark.parametrize("a_max", [2.0, 1e17, 1e20, 1e30, 1e154, 1e300])
def test_huge_acceleration_gives_the_cruise_speed_of_the_green(a_max):
    # red for 9 s, then green: arriving at 10 m/s in second 10 is green, but the green from
    # second 9 is reachable; with (nearly) instant acceleration the advice is 100 m / 9 s
    adv = advisory(10, 100, [0] * 9 + [1] * 10, v_min=0.0, v_max=13.89, a_max=a_max, horizon=math.inf)
    assert 100 / 9 <= adv <= 13.89
    if a_max >= 1e17:
        assert adv == pytest.approx(100 / 9, rel=1e-12)


def test_huge_distance_or_tiny_limits_give_no_restriction_or_a_finite_answer():
    assert advisory(0.2, 1e308, [0, 1], v_min=0, v_max=14, a_max=2, horizon=math.inf) == 14
    assert math.isfinite(
        advisory(10, 100, [0] * 9 + [1] * 10, v_min=1e-300, v_max=1e-299, a_max=1e-300, horizon=math.inf)
    )
