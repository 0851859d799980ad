"""SPaT conversion: phase forecasts and published programs → per-second green/red timelines."""

from __future__ import annotations

import numpy as np
import pytest

from forl_ma.channels import Forecast
from forl_ma.envs.tsc.signal_rules import yellow_state
from forl_ma.glosa.spat import (
    SignalProgram,
    forecast_segments,
    forecast_timeline,
    program_timeline,
    state_green,
    time_to_change,
)

# Two-phase light, 4 links: links 0, 1 green in phase 0; links 2, 3 green in phase 1.
P1 = SignalProgram(("GGrr", "rrGG"), yellow=2.0, all_red=0.0, step_length=3.0)


def fc(actions, time=30.0, step=3.0):
    return Forecast("tls0", time, step, np.asarray(actions))


# ------------------------------------------------------------------------------ symbols
def test_state_symbols():
    # G g O o -> green; y r s u -> red (yellow counts as red, 's' must stop first)
    assert state_green("GgOoyrsu").tolist() == [1, 1, 1, 1, 0, 0, 0, 0]
    assert state_green("r").dtype == np.int8
    for bad in ("GY", "Gx", ""):
        with pytest.raises(ValueError, match="unknown characters|non-empty"):
            state_green(bad)


def test_transition_state():
    # link0 G->r: y; link1 G->G: stays G; link2 g->r: y; link3 r->G: r (not yet green)
    assert yellow_state("GGgr", "rGrG") == "yGyr"
    with pytest.raises(ValueError, match="different lengths"):
        yellow_state("GG", "rrr")


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(greens=()), "empty"),
        (dict(greens=("GGrr", "rrG")), "different lengths"),
        (dict(greens=("GGxr",)), "unknown characters"),
        (dict(greens=("Gr",), yellow=1.0, link_lanes=("a", "")), "non-empty strings or None"),
        (dict(greens=("Gr",), yellow=-1.0), "yellow"),
        (dict(greens=("Gr",), yellow=1.0, step_length=0.0), "step_length"),
        (dict(greens=("Gr",), yellow=1.0, link_lanes=("a",)), "link_lanes has 1 entries for 2 links"),
    ],
)
def test_program_validation(kwargs, match):
    args = dict(yellow=2.0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        SignalProgram(**args)


# ------------------------------------------------------------------- forecast timelines
def test_kept_phase_then_change():
    # actions [0, 0, 1, 1] from t=30, green 0 already in force:
    # [30, 36) GGrr; 36: change 0->1: [36, 38) yyrr (yellow 2 s), [38, 42) rrGG
    tl = forecast_timeline(fc([0, 0, 1, 1]), P1, now=30.0, previous_action=0)
    assert tl.horizon == 12 and tl.links.shape == (4, 12) and tl.links.dtype == np.int8
    assert tl.link(0).tolist() == [1] * 6 + [0] * 6
    assert tl.link(1).tolist() == [1] * 6 + [0] * 6
    assert tl.link(2).tolist() == [0] * 8 + [1] * 4
    assert forecast_segments(P1, [0, 0, 1, 1], 30.0, 0) == [
        (30.0, 36.0, "GGrr"),
        (36.0, 38.0, "yyrr"),
        (38.0, 42.0, "rrGG"),
    ]


def test_change_with_yellow_and_all_red():
    # step 6 s, yellow 3 s, all-red 1 s; previous green 0, actions [1, 1, 0] from t=0:
    # step 0 [0,6): yellow [0,3) yyrr, all-red [3,4), green [4,6) rrGG
    # step 1 [6,12): rrGG kept
    # step 2 [12,18): yellow [12,15) rryy, all-red [15,16), green [16,18) GGrr
    prog = SignalProgram(("GGrr", "rrGG"), yellow=3.0, all_red=1.0, step_length=6.0)
    f = Forecast("tls0", 0.0, 6.0, [1, 1, 0])
    segs = forecast_segments(prog, f.actions, 0.0, 0)
    assert [s[2] for s in segs] == ["yyrr", "rrrr", "rrGG", "rryy", "rrrr", "GGrr"]
    tl = forecast_timeline(f, prog, now=0.0, previous_action=0)
    assert tl.horizon == 18
    assert tl.link(0).tolist() == [0] * 16 + [1] * 2
    assert tl.link(2).tolist() == [0] * 4 + [1] * 8 + [0] * 6


def test_link_green_in_both_phases_stays_green_through_transition():
    # GGrr -> GrGr: link 0 green in both keeps green through yellow and all-red (as the env's
    # all_red_state). yellow [10,12) "Gyrr", all-red [12,13) "Grrr", green [13,15) "GrGr"
    prog = SignalProgram(("GGrr", "GrGr"), yellow=2.0, all_red=1.0, step_length=5.0)
    assert [s[2] for s in forecast_segments(prog, [1], 10.0, 0)] == ["Gyrr", "Grrr", "GrGr"]
    tl = forecast_timeline(Forecast("t", 10.0, 5.0, [1]), prog, now=10.0, previous_action=0)
    assert tl.link(0).tolist() == [1] * 5
    assert tl.link(1).tolist() == [0] * 5
    assert tl.link(2).tolist() == [0, 0, 0, 1, 1]


def test_transition_spanning_decisions():
    # yellow 3 + all-red 2 > step 3: from t=0 (green 0 before), actions [1, 1, 1]:
    # yellow [0,3) yyrr, all-red [3,5) rrrr, green 1 [5,9)
    prog = SignalProgram(("GGrr", "rrGG"), yellow=3.0, all_red=2.0, step_length=3.0)
    assert forecast_segments(prog, [1, 1, 1], 0.0, 0) == [(0.0, 3.0, "yyrr"), (3.0, 5.0, "rrrr"), (5.0, 9.0, "rrGG")]
    # an action other than the target during the transition is read as the target (env mask)
    assert forecast_segments(prog, [1, 0, 1], 0.0, 0) == forecast_segments(prog, [1, 1, 1], 0.0, 0)
    # the next forecast, at t=3, with the decisions before it (0 at -3, kept; 1 at 0): the
    # transition still runs -> all-red [3,5), then green [5,9): link 2 = [0, 0, 1, 1, 1, 1]
    f = Forecast("t", 3.0, 3.0, [1, 1])
    tl = forecast_timeline(f, prog, now=3.0, previous_action=(0, 1))
    assert tl.link(2).tolist() == [0, 0, 1, 1, 1, 1]
    # an int says "no transition running": exact only when yellow + all_red <= step_length
    assert forecast_timeline(f, prog, now=3.0, previous_action=1).link(2).tolist() == [1] * 6
    with pytest.raises(ValueError, match="empty sequence"):
        forecast_timeline(f, prog, now=3.0, previous_action=())


def test_timeline_starts_at_now():
    # actions [0, 1] from 30, prev 0: [30,33) GGrr, [33,35) yyrr, [35,36) rrGG
    f = fc([0, 1])
    tl = forecast_timeline(f, P1, now=31.0, previous_action=0)
    assert tl.start == 31.0 and tl.horizon == 5  # floor(36 - 31)
    assert tl.link(0).tolist() == [1, 1, 0, 0, 0]
    assert tl.link(2).tolist() == [0, 0, 0, 0, 1]
    # fractional now: seconds [30.5,31.5) ... [34.5,35.5); T = floor(5.5) = 5. A second
    # that straddles a change to red/yellow ([32.5,33.5), [34.5,35.5)) counts as red.
    tl = forecast_timeline(f, P1, now=30.5, previous_action=0)
    assert tl.horizon == 5
    assert tl.link(0).tolist() == [1, 1, 0, 0, 0]
    assert tl.link(2).tolist() == [0, 0, 0, 0, 0]


def test_unknown_previous_phase_is_worst_case():
    # previous unknown: the first yellow (2 s) of step 0 is red for every link
    tl = forecast_timeline(fc([0, 0], time=0.0), P1, now=0.0, previous_action=None)
    assert tl.link(0).tolist() == [0, 0, 1, 1, 1, 1]
    assert tl.link(2).tolist() == [0] * 6


def test_ppo_light_gives_three_seconds_and_stale_gives_nothing():
    tl = forecast_timeline(fc([1]), P1, now=30.0, previous_action=1)
    assert tl.horizon == 3 and tl.link(2).tolist() == [1, 1, 1]
    stale = forecast_timeline(fc([1]), P1, now=40.0, previous_action=1)
    assert stale.horizon == 0 and stale.link(2).shape == (0,)


def test_forecast_timeline_errors():
    with pytest.raises(ValueError, match=">= the forecast's time"):
        forecast_timeline(fc([0]), P1, now=29.0, previous_action=0)
    with pytest.raises(ValueError, match="out of range: the program has 2 green phases"):
        forecast_timeline(fc([0, 5]), P1, now=30.0, previous_action=0)
    with pytest.raises(ValueError, match="out of range"):
        forecast_timeline(fc([0]), P1, now=30.0, previous_action=7)
    with pytest.raises(ValueError, match="step_length 5.0 s differs"):
        forecast_timeline(fc([0], step=5.0), P1, now=30.0, previous_action=0)
    with pytest.raises(ValueError, match="must be discrete"):
        forecast_timeline(Forecast("t", 0.0, 3.0, [[0.5]]), P1, now=0.0, previous_action=0)
    with pytest.raises(TypeError, match="expects a Forecast"):
        forecast_timeline([0, 1], P1, now=0.0, previous_action=0)
    tl = forecast_timeline(fc([0]), P1, now=30.0, previous_action=0)
    with pytest.raises(ValueError, match="link index 4 out of range"):
        tl.link(4)
    assert not tl.links.flags.writeable


def test_lane_aggregation():
    # lane N_0 feeds links 0 (G) and 1 (r); lane E_0 feeds links 2, 3 (both G)
    prog = SignalProgram(("GrGG", "rGrr"), yellow=2.0, link_lanes=("N_0", "N_0", "E_0", "E_0"))
    tl = forecast_timeline(fc([0]), prog, now=30.0, previous_action=0)
    assert tl.lane("N_0").tolist() == [0, 0, 0]  # "all": a through vehicle may face the red link
    assert tl.lane("N_0", rule="any").tolist() == [1, 1, 1]
    assert tl.lane("E_0").tolist() == [1, 1, 1]
    assert list(tl.lanes()) == ["N_0", "E_0"]
    with pytest.raises(ValueError, match="lane 'S_0' is not controlled"):
        tl.lane("S_0")
    with pytest.raises(ValueError, match="rule"):
        tl.lane("N_0", rule="most")
    with pytest.raises(ValueError, match="no link"):
        forecast_timeline(fc([0]), P1, now=30.0, previous_action=0).lane("N_0")


# -------------------------------------------------------------- published static programs
CYCLE = [("Gr", 5.0), ("yr", 2.0), ("rG", 5.0), ("ry", 2.0)]  # 14 s cycle


def test_fixed_time_cycle():
    # offset 0, now 3, 14 s: link 0 green on [0,5) and [14,19) -> t=3,4 and t=14,15,16
    tl = program_timeline(CYCLE, now=3.0, seconds=14)
    assert tl.horizon == 14
    assert tl.link(0).tolist() == [1, 1] + [0] * 9 + [1] * 3
    # link 1 green on [7,12) -> t=7..11 -> i=4..8
    assert tl.link(1).tolist() == [0] * 4 + [1] * 5 + [0] * 5


def test_fixed_time_offset():
    # offset 100 = 2 (mod 14): cycles start at 2, 16, ...; now=3 is 1 s into link 0's green
    # [2,7) -> t=3..6 green, [7,16) red, 16 green again
    tl = program_timeline(CYCLE, now=3.0, seconds=14, offset=100.0)
    assert tl.link(0).tolist() == [1] * 4 + [0] * 9 + [1]


def test_actuated_remaining_plan_is_not_extended():
    # plan from t=10: Gr for 4 s, yr for 3 s -> known until 17; now 11 -> T = 6
    plan = [("Gr", 4.0), ("yr", 3.0)]
    tl = program_timeline(plan, now=11.0, seconds=20, offset=10.0, cyclic=False)
    assert tl.horizon == 6 and tl.link(0).tolist() == [1, 1, 1, 0, 0, 0]
    assert program_timeline(plan, now=11.0, seconds=2, offset=10.0, cyclic=False).link(0).tolist() == [1, 1]
    with pytest.raises(ValueError, match="before the plan's start"):
        program_timeline(plan, now=5.0, seconds=5, offset=10.0, cyclic=False)


def test_fixed_time_light_published_as_a_forecast_matches_its_program():
    # A scripted fixed-time light on P1 holding each green for 3 steps publishes its next
    # cycle as a forecast from t=9 (green 0 in force before): step 0 [9,12) yellow yyrr [9,11)
    # then rrGG; [12,18) rrGG; step 3 [18,21) yellow rryy [18,20) then GGrr; [21,27) GGrr.
    # That is the static plan yyrr 2 s, rrGG 7 s, rryy 2 s, GGrr 7 s from t=9.
    f = Forecast("fixed", 9.0, 3.0, [1, 1, 1, 0, 0, 0])
    from_forecast = forecast_timeline(f, P1, now=9.0, previous_action=0)
    plan = [("yyrr", 2.0), ("rrGG", 7.0), ("rryy", 2.0), ("GGrr", 7.0)]
    from_program = program_timeline(plan, now=9.0, seconds=18, offset=9.0)
    np.testing.assert_array_equal(from_forecast.links, from_program.links)


@pytest.mark.parametrize(
    "phases, kwargs, match",
    [
        ([], {}, "empty"),
        ([("Gr", 5.0), ("G", 5.0)], {}, "different lengths"),
        ([("Gz", 5.0)], {}, "unknown characters"),
        ([("Gr", -1.0)], {}, ">= 0"),
        ([("Gr", 0.0)], {}, "total duration"),
        ([("Gr", 5.0)], {"seconds": -1}, "seconds"),
        ([("Gr", 5.0)], {"seconds": 2.5}, "seconds"),
        ([("Gr", 5.0)], {"link_lanes": ("a",)}, "link_lanes"),
    ],
)
def test_program_timeline_errors(phases, kwargs, match):
    args = dict(now=0.0, seconds=5)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        program_timeline(phases, **args)


# ------------------------------------------------------------------------ time to change
def test_time_to_change():
    assert time_to_change([1, 1, 0, 0, 1]) == 2
    assert time_to_change(np.array([0, 1], dtype=np.int8)) == 1
    assert time_to_change([1, 1, 1]) is None  # lasts at least the 3 known seconds
    assert time_to_change([]) is None
    tl = forecast_timeline(fc([0, 0, 1, 1]), P1, now=30.0, previous_action=0)
    assert time_to_change(tl.link(0)) == 6  # green until 36, then yellow
    assert time_to_change(tl.link(2)) == 8  # red until 38
    with pytest.raises(ValueError, match="1-D"):
        time_to_change(np.zeros((2, 2)))
