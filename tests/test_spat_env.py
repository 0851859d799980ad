"""The SPaT conversion reproduces, second by second, the signal states the traffic env's
TrafficSignal shows (no SUMO needed: the signal is driven with a stand-in connection)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from forl_ma.glosa.spat import SignalProgram, forecast_segments
from forl_ma.envs.tsc.traffic_signal import Link, ProgramPhase, TrafficSignal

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


def per_second(segments, start, seconds):
    out = []
    for i in range(seconds):
        t = start + i + 0.5
        out.append(next(s for a, b, s in segments if a <= t < b))
    return out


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
        history = tuple(applied[k - depth:k])
        start = float(k * delta_t)
        segs = forecast_segments(prog, actions[k:], start, history)
        got = per_second(segs, start, (len(actions) - k) * delta_t)
        assert got == shown[k * delta_t:], (actions, k)


def test_env_timeline_helper_agrees():
    # TrafficSignal.timeline(actions) (its own SPaT preview from a decision instant, green 0 in
    # force) equals the conversion with previous_action = 0
    ts = make_signal(3, 2, 1)
    ts.bind(_Conn(), 0.0)
    prog = SignalProgram(ts.green_phases, ts.yellow_time, ts.all_red_time, ts.delta_t, ts.link_lanes)
    actions = [1, 1, 3, 0, 0, 2]
    assert per_second(forecast_segments(prog, actions, 0.0, 0), 0.0, 18) == ts.timeline(actions)
