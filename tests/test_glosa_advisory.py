"""GLOSA advisory (paper Algorithm 1): every branch on hand-computed numbers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from forl_ma.glosa import advisory, min_arrival_time

R, G = 0, 1
KW = dict(v_min=5.0, v_max=15.0, a_max=2.0, horizon=30.0)


def tl(*runs):
    """tl((R, 8), (G, 2)) -> [0]*8 + [1]*2"""
    return np.array([s for s, n in runs for _ in range(n)], dtype=np.int8)


# ----------------------------------------------------------------------- earliest arrival
def test_min_arrival_time():
    # still accelerating at the line: v=10, a=2, d=24, v_max=20: t_a = 5 s would cover 75 m > 24,
    # so tau = (sqrt(10^2 + 2*2*24) - 10) / 2 = (14 - 10) / 2 = 2
    assert min_arrival_time(10.0, 24.0, 20.0, 2.0) == pytest.approx(2.0)
    # reaches v_max first: v=10, a=2, v_max=15, d=100: t_a = 2.5 s, s_a = 25 + 6.25 = 31.25 m,
    # tau = 2.5 + (100 - 31.25) / 15 = 2.5 + 4.58333 = 7.08333
    assert min_arrival_time(10.0, 100.0, 15.0, 2.0) == pytest.approx(85.0 / 12.0)
    # at or above v_max: d / v_max = 100 / 8
    assert min_arrival_time(10.0, 100.0, 8.0, 2.0) == pytest.approx(12.5)


# ----------------------------------------------------------------------------- activation
def test_stopped_vehicle_gets_v_max():
    assert advisory(0.05, 20.0, tl((R, 30)), **KW) == 15.0  # v < 0.1


def test_arrival_beyond_activation_horizon():
    # t_arr = floor(200 / 10) = 20 > T_act = 15 -> v_max, even though it arrives at red
    assert advisory(10.0, 200.0, tl((R, 30)), **{**KW, "horizon": 15.0}) == 15.0
    # boundary: t_arr = floor(100 / 10) = 10 = T_act is active -> red branch, next green 12:
    # 100 / 12 = 8.333
    assert advisory(10.0, 100.0, tl((R, 12), (G, 3)), **{**KW, "horizon": 10.0}) == pytest.approx(100 / 12)
    assert advisory(10.0, 100.0, tl((R, 12), (G, 3)), **{**KW, "horizon": 9.5}) == 15.0


def test_arrival_beyond_known_timeline():
    # a PPO light's 3 s: t_arr = floor(100 / 10) = 10 >= T = 3 -> nothing known -> v_max
    assert advisory(10.0, 100.0, tl((R, 3)), **KW) == 15.0
    # T = 10 covers seconds 0..9 only, arrival second 10 unknown -> v_max
    assert advisory(10.0, 100.0, tl((R, 10)), **KW) == 15.0
    assert advisory(10.0, 100.0, [], **KW) == 15.0


# ------------------------------------------------------------------------ arrival at red
def test_red_decelerate_to_next_green():
    # t_arr = 10 (red); no green before -> next green j = 12: clip(100 / 12, 5, 15) = 8.333
    assert advisory(10.0, 100.0, tl((R, 12), (G, 8)), **KW) == pytest.approx(8.3333333)


def test_red_next_green_clipped_to_v_min():
    # next green j = 30: 100 / 30 = 3.33 < v_min = 5 -> 5
    assert advisory(10.0, 100.0, tl((R, 30), (G, 5)), **KW) == 5.0


def test_red_outlasting_known_horizon_aims_at_its_end():
    # red for all T = 15 known seconds: aim at the first unknown second j = T = 15:
    # clip(100 / 15, 5, 15) = 6.667
    assert advisory(10.0, 100.0, tl((R, 15)), **KW) == pytest.approx(100 / 15)
    # and with T = 25: 100 / 25 = 4 -> clipped to v_min 5
    assert advisory(10.0, 100.0, tl((R, 25)), **KW) == 5.0


def test_red_accelerate_to_earlier_green_at_vmax():
    # t_arr = 10 (red); tau_min = 7.0833 (see test_min_arrival_time), floor = 7, second 7 is
    # green and 7 < 10 -> feasible; tau* = max(7, 7.0833) = tau_min -> accelerate fully: v_max
    assert advisory(10.0, 100.0, tl((G, 8), (R, 7)), **KW) == 15.0


def test_red_accelerate_to_earlier_green_at_computed_speed():
    # v=10, d=108 -> t_arr = floor(10.8) = 10, red. Green only in second 8, next green 12.
    # a_max=2, v_max=15: t_a = 2.5, s_a = 31.25, tau_min = 2.5 + 76.75 / 15 = 7.6167
    # -> j = 8 feasible (7.6167 < 9), tau* = 8 > tau_min:
    # v_hat = 10 + 2*8 - sqrt(4*64 - 4*(108 - 80)) = 26 - sqrt(144) = 14
    # (check: 10 -> 14 at 2 m/s^2 takes 2 s and 24 m, then 6 s * 14 = 84 m; 24 + 84 = 108)
    timeline = tl((R, 8), (G, 1), (R, 3), (G, 3))
    assert advisory(10.0, 108.0, timeline, **KW) == pytest.approx(14.0)
    # a_max = 0.25: tau_min = (sqrt(100 + 2*0.25*108) - 10) / 0.25 = (12.4097 - 10) * 4 = 9.639:
    # floor 9, second 9 is red -> no earlier green -> next green 12: 108 / 12 = 9
    assert advisory(10.0, 108.0, timeline, **{**KW, "a_max": 0.25}) == pytest.approx(9.0)
    # v_max = 12: t_a = 1, s_a = 11, tau_min = 1 + 97 / 12 = 9.083 -> floor 9 red -> 108 / 12 = 9
    assert advisory(10.0, 108.0, timeline, **{**KW, "v_max": 12.0}) == pytest.approx(9.0)


# ---------------------------------------------------------------------- arrival at green
def test_green_keep_speed():
    # t_arr = 10 green; seconds before it red -> no earlier green -> min(v, v_max) = 10
    assert advisory(10.0, 100.0, tl((R, 10), (G, 5)), **KW) == 10.0


def test_green_keep_speed_capped_at_v_max():
    # v = 10 above v_max = 8: tau_min = 100 / 8 = 12.5 -> no earlier option; min(10, 8) = 8
    assert advisory(10.0, 100.0, tl((G, 15)), **{**KW, "v_max": 8.0}) == 8.0


def test_green_all_along_go_fast():
    # all green: tau_min = 7.0833 -> second 7 feasible and earlier than t_arr = 10 -> v_max
    assert advisory(10.0, 100.0, tl((G, 15)), **KW) == 15.0


def test_green_earlier_green_window_computed_speed():
    # same numbers as the red case but the arrival second 10 is green: the earlier window
    # (second 8) still wins -> 14
    timeline = tl((R, 8), (G, 1), (R, 1), (G, 5))
    assert advisory(10.0, 108.0, timeline, **KW) == pytest.approx(14.0)


def test_at_the_stop_line():
    # d = 0 -> t_arr = 0. green: keep speed; red: next green j = 2 -> 0 / 2 = 0 -> v_min
    assert advisory(3.0, 0.0, tl((G, 3)), **KW) == 3.0
    assert advisory(3.0, 0.0, tl((R, 2), (G, 1)), **KW) == 5.0


def test_result_is_float_and_accepts_lists_and_bools():
    out = advisory(10, 100, [0] * 12 + [1] * 3, v_min=5, v_max=15, a_max=2, horizon=30)
    assert isinstance(out, float) and out == pytest.approx(100 / 12)
    assert advisory(10.0, 100.0, np.array([False] * 12 + [True] * 3), **KW) == pytest.approx(100 / 12)


# ------------------------------------------------------------------------------ validation
@pytest.mark.parametrize(
    "args, kwargs, match",
    [
        ((-1.0, 100.0), {}, "speed must be >= 0"),
        ((math.nan, 100.0), {}, "speed must be finite"),
        ((10.0, -5.0), {}, "distance must be >= 0"),
        ((10.0, math.inf), {}, "distance must be finite"),
        ((10.0, 100.0), {"v_min": 16.0}, "v_min \\(16.0\\) must not exceed v_max \\(15.0\\)"),
        ((10.0, 100.0), {"v_max": 0.0}, "v_max must be > 0"),
        ((10.0, 100.0), {"a_max": 0.0}, "a_max must be > 0"),
        ((10.0, 100.0), {"a_max": math.nan}, "a_max must be finite"),
        ((10.0, 100.0), {"horizon": -1.0}, "horizon must be >= 0"),
        ((10.0, 100.0), {"horizon": math.nan}, "horizon must be finite"),
    ],
)
def test_invalid_numbers(args, kwargs, match):
    with pytest.raises(ValueError, match=match):
        advisory(*args, tl((G, 15)), **{**KW, **kwargs})


@pytest.mark.parametrize(
    "timeline, match",
    [
        ([0, 1, 2], "values must be 0"),
        ([0.5, 1.0], "values must be 0"),
        ([np.nan, 1.0], "values must be 0"),
        (np.zeros((2, 3)), "1-D"),
        (["G", "r"], "values must be 0"),
    ],
)
def test_invalid_timeline(timeline, match):
    with pytest.raises(ValueError, match=match):
        advisory(10.0, 100.0, timeline, **KW)


def test_infinite_horizon_allowed():
    assert advisory(10.0, 100.0, tl((R, 12), (G, 3)), **{**KW, "horizon": math.inf}) == pytest.approx(100 / 12)
