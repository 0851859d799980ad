"""TrafficSignal: transitions, masks, fixed-time mapping; and in SUMO."""

import numpy as np
import pytest

from forl_ma.envs import intersection_v0
from forl_ma.envs.tsc.signal_rules import all_red_state, replay_states, yellow_state
from forl_ma.envs.tsc.traffic_signal import Link, ProgramPhase, TrafficSignal

PROGRAM = [ProgramPhase("GGrr", 30), ProgramPhase("yyrr", 3), ProgramPhase("rrGG", 20), ProgramPhase("rryy", 3)]
LINKS = [Link(0, "n_0", "s_0"), Link(1, "n_1", "e_0"), Link(2, "w_0", "e_0"), Link(3, "w_1", "s_0")]
LENGTHS = {"n_0": 100.0, "n_1": 100.0, "w_0": 80.0, "w_1": 80.0}


class FakeTL:
    """Records setRedYellowGreenState calls (the only piece faked in the tsc tests)."""

    def __init__(self):
        self.states = []

    def setRedYellowGreenState(self, tls, state):  # noqa: N802 - TraCI name
        self.states.append(state)


class FakeConn:
    def __init__(self):
        self.trafficlight = FakeTL()


def make(**kw):
    sig = TrafficSignal("J", PROGRAM, LINKS, LENGTHS, **kw)
    conn = FakeConn()
    sig.bind(conn, 0.0)
    return sig, conn


def run_seconds(sig, n):
    shown = []
    for _ in range(n):
        sig.tick()
        shown.append(sig.state)
    return shown


def test_static_description():
    sig, _ = make()
    assert sig.green_phases == ("GGrr", "rrGG")
    assert sig.n_green == 2
    assert sig.incoming_lanes == ("n_0", "n_1", "w_0", "w_1")
    assert sig.link_lanes == ["n_0", "n_1", "w_0", "w_1"]
    assert sig.approaches == {"n": ("n_0", "n_1"), "w": ("w_0", "w_1")}
    assert sig.program_green_index == (0, 1, 1, 0)
    assert sig.phase_lanes == ((0, 1), (2, 3))


def test_transition_states():
    assert yellow_state("GGrr", "rrGG") == "yyrr"
    assert yellow_state("GGgr", "GrrG") == "Gyyr"
    assert all_red_state("GGgr", "GrrG") == "Grrr"


def test_switch_inserts_yellow_then_green():
    sig, conn = make(delta_t=3, yellow_time=3)
    assert conn.trafficlight.states == ["GGrr"]
    assert sig.set_action(1, now=0.0) is True
    assert sig.in_transition
    assert run_seconds(sig, 6) == ["yyrr"] * 3 + ["rrGG"] * 3
    assert sig.green == 1 and not sig.in_transition
    assert conn.trafficlight.states == ["GGrr", "yyrr", "rrGG"]  # set only on change
    assert sig.time_in_green(6.0) == 3.0


def test_all_red_longer_than_decision_masks_actions():
    sig, _ = make(delta_t=3, yellow_time=3, all_red_time=2)
    sig.set_action(1, now=0.0)
    run_seconds(sig, 3)
    np.testing.assert_array_equal(sig.action_mask(3.0), [0, 1])  # all-red still running
    with pytest.raises(ValueError, match="not allowed"):
        sig.set_action(0, now=3.0)
    sig.set_action(1, now=3.0)  # the target is allowed
    assert run_seconds(sig, 3) == ["rrrr", "rrrr", "rrGG"]
    np.testing.assert_array_equal(sig.action_mask(6.0), [1, 1])


def test_min_green_masks_and_rejects():
    sig, _ = make(min_green=6)
    np.testing.assert_array_equal(sig.action_mask(3.0), [1, 0])
    with pytest.raises(ValueError, match="min_green"):
        sig.set_action(1, now=3.0)
    np.testing.assert_array_equal(sig.action_mask(6.0), [1, 1])


def test_action_outside_space_rejected():
    sig, _ = make()
    with pytest.raises(ValueError, match="outside"):
        sig.set_action(2, now=0.0)


def test_dynamics_follow_the_shared_replay_rule():
    sig, _ = make(delta_t=3, yellow_time=3)
    plan = [1, 1, 0, 0]
    shown = []
    for a in plan:
        sig.set_action(a, now=float(len(shown)))
        shown += run_seconds(sig, 3)
    assert shown == replay_states(sig.green_phases, plan, step=3, yellow=3)
    assert shown[:6] == ["yyrr"] * 3 + ["rrGG"] * 3


def test_rejected_action_changes_nothing():
    sig, conn = make(min_green=6)
    with pytest.raises(ValueError, match="min_green"):
        sig.set_action(1, now=3.0)
    assert (sig.green, sig.in_transition, sig.green_since) == (0, False, 0.0)
    assert run_seconds(sig, 1) == ["GGrr"]


def test_fixed_time_green():
    sig, _ = make()
    assert sig.fixed_time_green(0) == 0
    assert sig.fixed_time_green(29.9) == 0
    assert sig.fixed_time_green(31) == 1  # program's yellow leads to green 1
    assert sig.fixed_time_green(40) == 1
    assert sig.fixed_time_green(54) == 0  # second yellow leads back to green 0
    assert sig.fixed_time_green(56 + 1) == 0  # next cycle


def test_yellow_time_from_network():
    sig = TrafficSignal("J", PROGRAM, LINKS, LENGTHS, yellow_time=None)
    assert sig.yellow_time == 3


def test_bad_timings():
    with pytest.raises(ValueError, match="yellow_time"):
        TrafficSignal("J", PROGRAM, LINKS, LENGTHS, yellow_time=1.5)
    with pytest.raises(ValueError, match="no green"):
        TrafficSignal("J", [ProgramPhase("rrrr", 10)], LINKS, LENGTHS)


def test_transition_in_sumo_is_visible():
    """In SUMO: the shown state follows the rule and the observation flags the transition."""
    env = intersection_v0.parallel_env(episode_seconds=30)
    try:
        obs, infos = env.reset(seed=0)
        sig = env.signals["A0"]
        assert env.conn.trafficlight.getRedYellowGreenState("A0") == sig.green_phases[0]
        states = []
        env.add_step_listener(lambda e: states.append(e.conn.trafficlight.getRedYellowGreenState("A0")))
        obs, _, _, _, infos = env.step({"A0": 2})
        assert states == [yellow_state(sig.green_phases[0], sig.green_phases[2])] * 3
        assert infos["A0"]["green_phase"] == 2
        # the transition has just ended at the decision: green 2 starts now, time-in-green 0
        assert obs["A0"][2] == 1.0 and obs["A0"][4] == 0.0 and obs["A0"][5] == 0.0
        states.clear()
        obs, _, _, _, infos = env.step({"A0": 2})
        assert states == [sig.green_phases[2]] * 3
        assert obs["A0"][5] == pytest.approx(3 / 60)
    finally:
        env.close()


def test_transition_flag_in_observation_with_all_red():
    env = intersection_v0.parallel_env(episode_seconds=30, all_red_time=2)
    try:
        env.reset(seed=0)
        obs, _, _, _, infos = env.step({"A0": 1})
        assert obs["A0"][4] == 1.0  # still in all-red at the decision
        assert infos["A0"]["in_transition"] is True
        np.testing.assert_array_equal(infos["A0"]["action_mask"], [0, 1, 0, 0])
        with pytest.raises(ValueError, match="not allowed"):
            env.step({"A0": 3})
    finally:
        env.close()
