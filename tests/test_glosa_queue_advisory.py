"""The queue-aware advisory variant: each of its choices on hand-built cases, and the paper's
Algorithm 1 unchanged when every choice is off."""

from __future__ import annotations

import math

import numpy as np
import pytest

from forl_ma.glosa import GlosaConfig
from forl_ma.glosa.advisory import advisory_unchecked, min_arrival_time
from forl_ma.glosa.config import ADVISORY_COMPONENTS, ADVISORY_VARIANTS, DEFAULT_ADVISORY
from forl_ma.glosa.queue_advisory import (
    ADVISORY_FLAGS,
    catches_green_faster,
    full_speed_cruise,
    passable_timeline,
    queue_aware_advisory,
)

P = dict(v_min=5.0, v_max=14.0, a_max=2.0, horizon=60.0)
OFF = {f: False for f in ADVISORY_FLAGS}


def only(*names: str) -> dict:
    return {f: f in names for f in ADVISORY_FLAGS}


def test_every_choice_off_is_algorithm_1():
    rng = np.random.default_rng(0)
    for _ in range(500):
        tl = rng.integers(0, 2, size=int(rng.integers(0, 40))).tolist()
        v, d = float(rng.uniform(0, 16)), float(rng.uniform(0, 300))
        assert queue_aware_advisory(v, d, tl, **P, queue_ahead=3, queue_halting=2, **OFF) == advisory_unchecked(
            v, d, tl, **P
        )


def test_release_on_green_does_not_freeze_a_slow_vehicle():
    # 5 m/s, 40 m ahead: arrives in second 8, green, no earlier green: Algorithm 1 keeps 5 m/s
    tl = [0] * 8 + [1] * 30
    assert advisory_unchecked(5.0, 40.0, tl, **P) == 5.0
    assert queue_aware_advisory(5.0, 40.0, tl, **P, **only("release_on_green")) == 14.0


def test_earliest_arrival_needs_release_on_green():
    # 2 m/s leaving a queue, 30 m ahead, green: judged by the earliest arrival the vehicle
    # arrives at green; "keep the speed" would then hold it at 2 m/s (the ablation's 90 s waiting)
    tl = [1] * 30
    assert queue_aware_advisory(2.0, 30.0, tl, **P, **only("earliest_arrival")) == 2.0
    assert queue_aware_advisory(2.0, 30.0, tl, **P, **only("earliest_arrival", "release_on_green")) == 14.0


def test_earliest_arrival_judges_arrival_at_full_acceleration():
    # 3 m/s, 60 m ahead: ⌊d/v⌋ = 20; accelerating to 14 m/s it arrives in second 6 (red)
    tl = [0] * 10 + [1] * 20
    assert 6 <= min_arrival_time(3.0, 60.0, 14.0, 2.0) < 7
    new = queue_aware_advisory(3.0, 60.0, tl, **P, **only("release_on_green", "earliest_arrival"))
    assert new == pytest.approx(60.0 / 10)  # arrive when the green starts (second 10)


def test_passable_timeline_delays_each_green_by_its_queue():
    tl = [1, 1, 1, 0, 0, 1, 1, 1, 1, 1, 1, 1, 1, 1]
    # 2 halting now: 2·1.6 = 3.2 s → the current green (3 s) is not passable at all;
    # 3 ahead at the next red: 3 + 3·1.6 = 7.8 s → the green from second 5 passable from 13
    out = passable_timeline(tl, queue_ahead=3, queue_halting=2, headway_s=1.6, startup_s=3.0)
    assert out == [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1]
    assert passable_timeline(tl, 0, 0, 1.6, 3.0) == tl  # no queue: no delay (a moving vehicle)


def test_queue_ahead_makes_a_vehicle_slow_down_for_a_green_it_would_otherwise_reach():
    tl = [0] * 5 + [1] * 30
    flags = only("earliest_arrival", "release_on_green", "queue")
    # 100 m at 14 m/s: arrives at ~7.1 s, in the green: no advice without a queue
    assert queue_aware_advisory(14.0, 100.0, tl, **P, **flags) == 14.0
    # 4 vehicles ahead: passable from 5 + ceil(3 + 6.4) = 15 → 100 m / 15 s
    assert queue_aware_advisory(14.0, 100.0, tl, **P, queue_ahead=4, **flags) == pytest.approx(100.0 / 15)


def test_known_green_gives_no_advice_on_a_red_whose_end_is_unknown():
    tl = [0, 0, 0]  # a PPO light's 3 s: red, nothing known after
    assert advisory_unchecked(14.0, 30.0, tl, **P) == pytest.approx(10.0)  # aims at second 3
    assert queue_aware_advisory(14.0, 30.0, tl, **P, **only("known_green")) == 14.0


def test_feasible_only_gives_no_advice_below_v_min():
    tl = [0] * 50 + [1] * 10
    # 100 m to a green in 50 s needs 2 m/s < v_min: Algorithm 1 crawls at v_min, the variant does not advise
    assert advisory_unchecked(14.0, 100.0, tl, **P) == 5.0
    assert queue_aware_advisory(14.0, 100.0, tl, **P, **only("feasible_only")) == 14.0
    assert queue_aware_advisory(14.0, 300.0, tl, **P, **only("feasible_only")) == pytest.approx(6.0)  # feasible


def test_full_speed_cruise_solves_its_equation():
    d, tau, w, a = 150.0, 20.0, 14.0, 2.0
    x = full_speed_cruise(d, tau, w, a)
    assert x is not None and 0 < x < w
    assert x * tau + (w - x) ** 2 / (2 * a) == pytest.approx(d)
    assert full_speed_cruise(1.0, 100.0, w, a) is None  # the acceleration alone takes longer


def test_full_speed_arrival_aims_past_the_green_start_and_accelerates_at_the_end():
    tl = [0] * 20 + [1] * 20
    flags = only("earliest_arrival", "release_on_green", "full_speed_arrival")
    x = queue_aware_advisory(14.0, 200.0, tl, **P, **flags)
    assert x == pytest.approx(full_speed_cruise(200.0, 20.5, 14.0, 2.0))
    # close to the line at low speed: accelerate at a_max now
    assert queue_aware_advisory(6.0, 30.0, [0] * 6 + [1] * 20, **P, **flags) == pytest.approx(8.0)


def test_catches_green_faster():
    tl = [1] * 8 + [0] * 20
    # 120 m at 12 m/s: 10 s at 12 m/s (misses the green ending at 8 s), ~8.6 s at 14 m/s... still misses
    assert not catches_green_faster(12.0, 120.0, tl, v_max=12.0, v_fast=14.0, a_max=2.0)
    # 100 m: 8.33 s at 12 m/s (misses), 7.1 s at 14 m/s (catches)
    assert catches_green_faster(12.0, 100.0, tl, v_max=12.0, v_fast=14.0, a_max=2.0)
    assert not catches_green_faster(12.0, 60.0, tl, v_max=12.0, v_fast=14.0, a_max=2.0)  # makes it anyway
    assert not catches_green_faster(12.0, 100.0, [0] + tl, v_max=12.0, v_fast=14.0, a_max=2.0)  # red now


def test_config_variants_and_components():
    assert GlosaConfig().advisory == DEFAULT_ADVISORY
    assert GlosaConfig(advisory="paper").components == frozenset()
    assert GlosaConfig().components == frozenset(ADVISORY_VARIANTS[DEFAULT_ADVISORY])
    cfg = GlosaConfig(advisory=["queue", "earliest_arrival"])
    assert cfg.advisory == ["earliest_arrival", "queue"]  # canonical order
    assert GlosaConfig.coerce(cfg.to_dict()) == cfg
    assert set(ADVISORY_COMPONENTS) >= set(ADVISORY_VARIANTS["queue_aware"])
    with pytest.raises(ValueError, match="advisory"):
        GlosaConfig(advisory="fast")
    with pytest.raises(ValueError, match="unknown components"):
        GlosaConfig(advisory=["queue", "teleport"])
    with pytest.raises(TypeError, match="advisory"):
        GlosaConfig(advisory=3)
    assert GlosaConfig().range_m is None and not math.isfinite(GlosaConfig().range_m or math.inf)
