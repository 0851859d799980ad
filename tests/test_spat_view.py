"""SignalView: a receiver's newest delivered forecast of one light → timelines; end to end with
Channel and the GLOSA advisory."""

from __future__ import annotations

import numpy as np
import pytest

from forl_ma.channels import Channel, Forecast, Latency
from forl_ma.glosa import advisory
from forl_ma.glosa.signal_view import SignalView
from forl_ma.glosa.spat import SignalProgram

P1 = SignalProgram(("GGrr", "rrGG"), yellow=2.0, all_red=0.0, step_length=3.0)
KW = dict(v_min=5.0, v_max=15.0, a_max=2.0, horizon=30.0)


def fc(time, actions):
    return Forecast("tls0", time, 3.0, np.asarray(actions))


def test_nothing_delivered_gives_empty_timeline_and_no_advice():
    view = SignalView(P1)
    tl = view.timeline(10.0)
    assert tl.horizon == 0 and tl.link(2).shape == (0,)
    assert advisory(10.0, 30.0, tl.link(2), **KW) == 15.0  # nothing known -> v_max


def test_first_message_previous_unknown_is_worst_case():
    view = SignalView(P1)
    assert view.update(fc(30.0, [0, 0]))
    assert view.previous_action is None
    assert view.timeline(30.0).link(0).tolist() == [0, 0, 1, 1, 1, 1]  # possible yellow [30, 32)


def test_previous_action_taken_from_previous_message():
    view = SignalView(P1)
    view.update(fc(30.0, [0, 0, 1]))
    # new forecast at 33: the old one announced 0 for [33-, 33) -> previous 0 -> change 0->1:
    # yellow [33, 35), green phase 1 [35, 39)
    assert view.update(fc(33.0, [1, 1]))
    assert view.previous_action == 0
    assert view.timeline(33.0).link(2).tolist() == [0, 0, 1, 1, 1, 1]
    # kept phase: the next forecast at 36 keeps 1 -> no yellow
    view.update(fc(36.0, [1]))
    assert view.previous_action == 1
    assert view.timeline(36.0).link(2).tolist() == [1, 1, 1]


def test_gap_after_a_lost_message_makes_previous_unknown():
    view = SignalView(P1)
    view.update(fc(30.0, [1]))  # covers [30, 33) only
    view.update(fc(36.0, [1]))  # 33..36 unknown: what was in force at 36- is not known
    assert view.previous_action is None
    assert view.timeline(36.0).link(2).tolist() == [0, 0, 1]
    # the receiver may know better (e.g. it sees the light): explicit previous_action wins
    view.update(fc(39.0, [1]), previous_action=1)
    assert view.timeline(39.0).link(2).tolist() == [1, 1, 1]


def test_older_or_same_messages_are_ignored_and_timelines_cached():
    view = SignalView(P1)
    new = fc(33.0, [1, 1])
    view.update(new)
    assert not view.update(fc(30.0, [0]))
    assert not view.update(fc(33.0, [0]))
    assert not view.update(None)
    assert view.message is new
    assert view.timeline(34.0) is view.timeline(34.0)
    with pytest.raises(TypeError, match="Forecast or None"):
        view.update([1, 1])
    with pytest.raises(TypeError, match="SignalProgram"):
        SignalView(("GGrr",))
    view.reset()
    assert view.message is None and view.timeline(34.0).horizon == 0


def test_end_to_end_channel_view_advisory():
    # The light holds phase 0 and at t=30 announces [0, 1, 1, 1, 1]; latency 1 s.
    ch = Channel(Latency(1.0))
    ch.subscribe("fleet")
    view = SignalView(P1)
    ch.publish(fc(27.0, [0]))
    view.update(ch.latest("fleet", "tls0", 28.0))
    ch.publish(fc(30.0, [0, 1, 1, 1, 1]))
    view.update(ch.latest("fleet", "tls0", 30.0))
    assert view.message.time == 27.0  # the new forecast is still in flight
    view.update(ch.latest("fleet", "tls0", 31.0))
    assert view.message.time == 30.0 and view.previous_action == 0
    # From 31: [30,33) green 0, yellow [33,35), phase 1 green [35,45): link 2 (phase 1)
    # i = 0..3 red (31..34), i = 4..13 green -> T = 14
    lane = view.timeline(31.0).link(2)
    assert lane.tolist() == [0] * 4 + [1] * 10
    # vehicle at 10 m/s, 30 m: t_arr = 3 (red). tau_min = (sqrt(100 + 2*2*30) - 10) / 2 = 2.416,
    # floor 2: second 2 is red -> no earlier green; next green j = 4: 30 / 4 = 7.5 m/s
    assert advisory(10.0, 30.0, lane, **KW) == pytest.approx(7.5)
    # a vehicle on phase 0's link 0: green 31, 32 then red until the end of the known horizon
    # (14 s). At 10 m/s, 15 m: t_arr = 1 (green); tau_min = (sqrt(100 + 60) - 10) / 2 = 1.32,
    # floor 1 = t_arr -> no earlier second -> keep 10 m/s
    assert advisory(10.0, 15.0, view.timeline(31.0).link(0), **KW) == 10.0


def test_history_reproduces_a_transition_spanning_decisions():
    # yellow 3 + all-red 2 > step 3: the view passes the last ceil(5/3) = 2 decisions
    prog = SignalProgram(("GGrr", "rrGG"), yellow=3.0, all_red=2.0, step_length=3.0)
    view = SignalView(prog)
    view.update(fc(0.0, [0]))
    view.update(fc(3.0, [1, 1]))  # 0 -> 1 at t=3: yellow [3,6), all-red [6,8), green [8, ...)
    view.update(fc(6.0, [1, 1]))
    assert view.previous_action == (0, 1)
    assert view.timeline(6.0).link(2).tolist() == [0, 0, 1, 1, 1, 1]


def test_history_with_a_lost_message_is_unknown():
    prog = SignalProgram(("GGrr", "rrGG"), yellow=3.0, all_red=2.0, step_length=3.0)
    view = SignalView(prog)
    view.update(fc(0.0, [0]))
    view.update(fc(6.0, [1, 1]))  # the message of t=3 was lost: the decision at 3 is unknown
    assert view.previous_action is None
    # worst case: red for yellow + all-red = 5 s, then green
    assert view.timeline(6.0).link(2).tolist() == [0] * 5 + [1]
    # a forecast covering the gap stands in for the lost executed action
    view.reset()
    view.update(fc(0.0, [0, 1]))
    view.update(fc(6.0, [1, 1]))
    assert view.previous_action == (0, 1)
