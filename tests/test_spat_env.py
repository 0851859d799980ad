"""The SPaT conversion reproduces, second by second, the signal states the traffic env shows:
with a stand-in connection (many timings, decision histories), and on a real SUMO run where
the states SUMO reports are compared with the shared rules' replay and the SPaT segments."""

from __future__ import annotations

import math

import numpy as np
import pytest

from forl_ma.channels import Forecast
from forl_ma.envs import intersection_v0
from forl_ma.envs.tsc.signal_rules import replay_states, states_per_second
from forl_ma.envs.tsc.traffic_signal import Link, ProgramPhase, TrafficSignal
from forl_ma.glosa.spat import SignalProgram, forecast_segments, forecast_timeline, state_green

GREENS = ("GGgrrrrr", "rrrGGgrr", "GrrrrrGG", "rrGrrrGr")  # links shared between phases, 'g' too


class _Recorder:
    def __init__(self):
        self.shown = []

    def setRedYellowGreenState(self, tls, state):
        self.shown.append(state)


class _Conn:
    def __init__(self):
        self.trafficlight = _Recorder()


def make_signal(delta_t, yellow, all_red):
    program = [ProgramPhase(g, 10.0) for g in GREENS]
    links = [Link(i, f"in{i // 2}_0", f"out{i}_0") for i in range(len(GREENS[0]))]
    lanes = {f"in{i}_0": 100.0 for i in range(4)}
    return TrafficSignal("tls0", program, links, lanes, delta_t=delta_t, yellow_time=yellow, all_red_time=all_red)


def run_env(ts, actions, applied=None):
    """States the env shows in each simulated second when deciding ``actions`` from t=0.

    An action the env's mask forbids (only during a transition) is replaced by the allowed one
    (the env itself would raise), which is how the SPaT conversion reads it; the actions
    actually applied are appended to ``applied``."""
    ts.bind(_Conn(), 0.0)
    out = []
    for k, a in enumerate(actions):
        now = float(k * ts.delta_t)
        mask = ts.action_mask(now)
        a = a if mask[a] else int(np.flatnonzero(mask)[0])
        ts.set_action(a, now)
        if applied is not None:
            applied.append(a)
        for _ in range(ts.delta_t):
            ts.tick()
            out.append(ts.state)
    return out


per_second = states_per_second


@pytest.mark.parametrize("delta_t, yellow, all_red", [(3, 3, 0), (3, 2, 1), (3, 0, 0), (5, 3, 1), (3, 3, 2), (2, 3, 2)])
def test_states_match_traffic_signal(delta_t, yellow, all_red):
    ts = make_signal(delta_t, yellow, all_red)
    prog = SignalProgram(ts.green_phases, ts.yellow_time, ts.all_red_time, ts.delta_t, ts.link_lanes)
    rng = np.random.default_rng(delta_t * 100 + yellow * 10 + all_red)
    for _ in range(20):
        actions = rng.integers(0, len(GREENS), size=12).tolist()
        expected = run_env(ts, actions)
        # green 0 is shown at bind: previous_action = 0
        got = per_second(forecast_segments(prog, actions, 0.0, 0), 0.0, len(actions) * delta_t)
        assert got == expected, (actions, got, expected)


@pytest.mark.parametrize("delta_t, yellow, all_red", [(3, 3, 0), (3, 3, 2), (2, 3, 2)])
def test_forecast_mid_run_with_decision_history_matches(delta_t, yellow, all_red):
    # a receiver reading a forecast issued at decision k, knowing the ceil((yellow + all_red) /
    # delta_t) decisions before it, sees what the env then shows (also while a transition from
    # before k still runs). The decisions are the applied (admissible) ones: the env rejects
    # others, so those are what a light announces as executed.
    ts = make_signal(delta_t, yellow, all_red)
    prog = SignalProgram(ts.green_phases, ts.yellow_time, ts.all_red_time, ts.delta_t, ts.link_lanes)
    depth = max(1, math.ceil((yellow + all_red) / delta_t))
    rng = np.random.default_rng(7)
    for _ in range(20):
        actions = rng.integers(0, len(GREENS), size=12).tolist()
        applied: list[int] = []
        shown = run_env(ts, actions, applied)
        k = int(rng.integers(depth, 8))
        history = tuple(applied[k - depth : k])
        start = float(k * delta_t)
        segs = forecast_segments(prog, actions[k:], start, history)
        got = per_second(segs, start, (len(actions) - k) * delta_t)
        assert got == shown[k * delta_t :], (actions, k)


def test_sumo_shows_what_the_shared_rules_and_spat_predict():
    # real SUMO: 3 s decisions, 3 s yellow + 2 s all-red (a transition spans two decisions), 4 s
    # min green; masked random decisions. What SUMO reports each second equals the shared
    # rules' replay of the applied decisions, the SPaT segments of the whole sequence, and the
    # SPaT timeline of a mid-run forecast with its decision history.
    env = intersection_v0.parallel_env(episode_seconds=90, yellow_time=3, all_red_time=2, min_green=4)
    try:
        _, infos = env.reset(seed=0)
        sig = env.signals["A0"]
        shown = []
        env.add_step_listener(lambda e: shown.append(e.conn.trafficlight.getRedYellowGreenState("A0")))
        rng = np.random.default_rng(3)
        applied = []
        while env.agents:
            allowed = np.flatnonzero(infos["A0"]["action_mask"])
            a = int(rng.choice(allowed))
            applied.append(a)
            _, _, _, _, infos = env.step({"A0": a})
    finally:
        env.close()
    assert len(shown) == 90 and len(set(applied)) == sig.n_green
    assert shown == replay_states(sig.green_phases, applied, step=3, yellow=3, all_red=2)
    prog = SignalProgram(sig.green_phases, sig.yellow_time, sig.all_red_time, sig.delta_t, sig.link_lanes)
    assert per_second(forecast_segments(prog, applied, 0.0, 0), 0.0, 90) == shown
    k = 11  # a forecast issued at t = 33 s, knowing the two decisions before it
    tl = forecast_timeline(
        Forecast("A0", 3.0 * k, 3.0, np.asarray(applied[k : k + 5])),
        prog,
        now=3.0 * k,
        previous_action=tuple(applied[k - 2 : k]),
    )
    expected = np.stack([state_green(st) for st in shown[3 * k : 3 * k + 15]], axis=1)
    np.testing.assert_array_equal(tl.links, expected)
