"""``waiting="meandata"``: the waiting vehicle-seconds from SUMO's laneData, read at decisions.

Opt-in and faster (no per-second read); SUMO counts a vehicle inserted at a standstill and one
changing lanes at a crawl a little differently, so the totals may be slightly lower than the
exact per-second count. Everything read at the decision instant is unchanged.
"""

import random

import numpy as np
import pytest

from forl_ma.envs import tsc_v0
from tests.tsc_reference import NET_2X2, ROU_2X2


def _episode(waiting: str) -> list:
    env = tsc_v0.parallel_env(
        net_file=NET_2X2, route_file=ROU_2X2, episode_seconds=300, co2="none", vehicle_records=False, waiting=waiting
    )
    out = []
    try:
        _, infos = env.reset(seed=1)
        rng = random.Random(1)
        while env.agents:
            _, _, _, _, infos = env.step({a: rng.randrange(env.action_space(a).n) for a in env.agents})
            out.append(infos)
    finally:
        env.close()
    return out


def test_meandata_waiting_matches_the_per_second_count():
    exact, fast = _episode("exact"), _episode("meandata")
    assert len(exact) == len(fast)
    for e, f in zip(exact, fast):
        for a in e:
            np.testing.assert_array_equal(e[a]["incoming_halting"], f[a]["incoming_halting"])
            np.testing.assert_array_equal(e[a]["incoming_vehicles"], f[a]["incoming_vehicles"])
    a = next(iter(exact[-1]))
    total_exact = exact[-1][a]["metrics"]["waiting_veh_s"]
    total_fast = fast[-1][a]["metrics"]["waiting_veh_s"]
    assert total_exact > 1000  # the lights saw queues
    assert total_fast == pytest.approx(total_exact, rel=5e-3)
    per_light = [sum(-i[a]["reward_terms"]["waiting"] for i in run) for run in (exact, fast)]
    assert per_light[1] == pytest.approx(per_light[0], rel=2e-2)


def test_unknown_waiting_mode_is_named():
    with pytest.raises(ValueError, match="waiting must be one of"):
        tsc_v0.parallel_env(net_file=NET_2X2, route_file=ROU_2X2, waiting="fast")
