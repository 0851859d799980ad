"""All-or-nothing steps on the multi-light envs: a rejected action dict changes no light, and
the corrected retry gives exactly what a run without the rejected step gives."""

from __future__ import annotations

import math

import numpy as np
import pytest

from forl_ma.envs import arterial_v0, grid_v0

# three decisions at min_green = 6 s: at t = 6 s the last light switches (its new green starts
# at t = 9 s after the 3 s yellow), so at t = 9 s every other light may switch and it may not.
MIN_GREEN = 6


def _lights(env):
    return {
        a: (s.green, s.in_transition, s.green_since, env.conn.trafficlight.getRedYellowGreenState(a))
        for a, s in env.signals.items()
    }


def _run(module, bad_actions):
    env = module.parallel_env(seed=1, episode_seconds=30, min_green=MIN_GREEN)
    try:
        agents = list(env.possible_agents)
        last = agents[-1]
        env.reset(seed=1)
        env.step({a: 0 for a in agents})
        env.step({a: 0 for a in agents})
        env.step({a: (1 if a == last else 0) for a in agents})  # t = 6: the last light switches
        before = (env.sim_time, _lights(env))
        errors = []
        for bad in bad_actions(agents, last):
            with pytest.raises((ValueError, TypeError)) as exc:
                env.step(bad)
            errors.append(str(exc.value))
            assert (env.sim_time, _lights(env)) == before, f"rejected {bad} changed the env"
        good = {a: (1 if a == last else 2) for a in agents}  # every other light switches
        obs, rewards, _, _, infos = env.step(good)
        assert {a: i["green_phase"] for a, i in infos.items()} == good
        out = [(obs, rewards, {a: i["signal_state"] for a, i in infos.items()})]
        while env.agents:
            obs, rewards, _, _, infos = env.step({a: 2 if a != last else 1 for a in env.agents})
            out.append((obs, rewards, {a: i["signal_state"] for a, i in infos.items()}))
        return errors, out
    finally:
        env.close()


def _bad_dicts(agents, last):
    switch = {a: 2 for a in agents if a != last}
    return [
        {**switch, last: 2},  # the last light is masked (its green is 0 s old < min_green)
        {**switch, last: 7},  # outside Discrete(4)
        {**switch, last: math.nan},
        {**switch, last: np.float64(np.inf)},
        {**switch, last: np.array([1, 1])},
        {**switch},  # the last light's action missing
        {**switch, last: 1, "Z9": 0},  # an unknown agent
    ]


@pytest.mark.parametrize("module", [grid_v0, arterial_v0], ids=["grid_v0", "arterial_v0"])
def test_rejected_step_changes_nothing_and_the_retry_works(module):
    errors, after_retry = _run(module, _bad_dicts)
    assert "not allowed" in errors[0] and "min_green" in errors[0]
    assert "outside" in errors[1] and "finite" in errors[2] and "finite" in errors[3]
    assert "scalar" in errors[4] and "no action" in errors[5] and "unknown agents" in errors[6]
    _, clean = _run(module, lambda agents, last: [])
    assert len(after_retry) == len(clean)
    for (o1, r1, s1), (o2, r2, s2) in zip(after_retry, clean):
        assert r1 == r2 and s1 == s2
        for a in o1:
            np.testing.assert_array_equal(o1[a], o2[a])
