"""Scripted controllers: same action interface as a learner, sensible choices."""

import numpy as np
import pytest

from forl_ma.envs import grid_v0, intersection_v0
from forl_ma.envs.tsc.controllers import (
    ActuatedController,
    FixedTimeController,
    GreedyQueueController,
    MaxPressureController,
    make_controllers,
)


def run_episode(env, controllers):
    obs, infos = env.reset(seed=0)
    actions = []
    while env.agents:
        acts = {a: controllers[a].act(obs[a], infos[a]) for a in env.agents}
        for a, v in acts.items():
            assert env.action_space(a).contains(v)
        actions.append(acts)
        obs, rew, term, trunc, infos = env.step(acts)
    return actions, infos


@pytest.mark.parametrize("kind", ["fixed_time", "max_pressure", "greedy"])
def test_controllers_run_an_episode(kind):
    env = intersection_v0.parallel_env(episode_seconds=240)
    try:
        ctrl = make_controllers(env, kind)
        actions, infos = run_episode(env, ctrl)
        assert len(actions) == 80
        assert len({a["A0"] for a in actions}) >= 2  # it does switch
        assert infos["A0"]["episode_metrics"]["throughput"] > 0
    finally:
        env.close()


def test_fixed_time_follows_the_network_program():
    env = intersection_v0.parallel_env(episode_seconds=90)
    try:
        sig = env.signals["A0"]
        ctrl = FixedTimeController(sig)
        actions, _ = run_episode(env, {"A0": ctrl})
        seq = [a["A0"] for a in actions]
        # program: 27 s green 0, 3 s yellow, 12 s green 1, 3 y, 27 s green 2, 3 y, 12 s green 3, 3 y (90 s)
        expected = [sig.fixed_time_green(3 * k) for k in range(30)]
        assert seq == expected
        assert seq[:9] == [0] * 9 and seq[9:14] == [1] * 5 and seq[14:24] == [2] * 10 and seq[24:29] == [3] * 5
    finally:
        env.close()


def test_actuated_runs_sumo_program():
    env = intersection_v0.parallel_env(episode_seconds=300, **ActuatedController.env_kwargs("A0"))
    try:
        ctrl = ActuatedController(env.signals["A0"])
        obs, infos = env.reset(seed=0)
        assert env.conn.trafficlight.getProgram("A0") == "forl_actuated"
        greens = set()
        while env.agents:
            a = ctrl.act(obs["A0"], infos["A0"])
            greens.add(a)
            # whatever is sent, SUMO's logic runs the light (documented, not a rewrite)
            obs, rew, term, trunc, infos = env.step({"A0": a})
        assert len(greens) >= 3
    finally:
        env.close()


def test_max_pressure_by_hand():
    env = intersection_v0.parallel_env(episode_seconds=3)
    try:
        sig = env.signals["A0"]
        mp = MaxPressureController(sig)
        n_in = np.zeros(len(sig.incoming_lanes))
        n_out = np.zeros(len(sig.outgoing_lanes))
        left_lanes = list(sig.phase_priority_lanes[3])  # E-W protected left lanes
        assert left_lanes and set(left_lanes) <= set(sig.phase_lanes[2])  # permissive in phase 2
        n_in[left_lanes] = 5  # only E-W left-turn lanes are loaded
        info = {
            "incoming_vehicles": n_in,
            "outgoing_vehicles": n_out,
            "green_phase": 0,
            "action_mask": np.ones(4, dtype=np.int8),
            "incoming_halting": n_in,
        }
        scores = mp.scores(info)
        assert scores[3] == scores.max() > 0 and scores[0] == 0
        # phase 2 also serves the E-W lefts (permissive): tie with 3 goes to the first argmax
        assert mp.act(None, info) in (2, 3)
        greedy = GreedyQueueController(sig)
        assert greedy.act(None, info) == 3  # only protected links count
        info["action_mask"] = np.array([1, 0, 0, 0], dtype=np.int8)
        assert MaxPressureController(sig).act(None, info) == 0  # respects the mask
    finally:
        env.close()


def test_controllers_on_grid():
    env = grid_v0.parallel_env(episode_seconds=60)
    try:
        actions, _ = run_episode(env, make_controllers(env, "max_pressure"))
        assert set(actions[0]) == set(env.possible_agents)
    finally:
        env.close()


def test_unknown_controller():
    env = intersection_v0.parallel_env(episode_seconds=3)
    try:
        with pytest.raises(ValueError, match="unknown controller"):
            make_controllers(env, "genius")
    finally:
        env.close()
