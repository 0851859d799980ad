"""Trip records read through libsumo (``forl_ma.envs.tsc.trips``) equal SUMO's tripinfo file."""

import math

import pytest

from forl_ma.envs import intersection_v0
from forl_ma.envs.tsc.metrics import parse_tripinfo


def test_records_equal_sumo_tripinfo_output(tmp_path):
    """Every vehicle of a 600 s episode, finished or still driving at the end, with the env's
    cyclic actions: same ids, times, waiting, stops, time loss and distance as tripinfo."""
    path = tmp_path / "tripinfo.xml"
    env = intersection_v0.parallel_env(
        episode_seconds=600, sumo_args=["--tripinfo-output", str(path), "--tripinfo-output.write-unfinished", "true"]
    )
    env.reset(seed=3)
    k = 0
    while env.agents:
        k += 1
        env.step({a: (k // 4) % env.action_space(a).n for a in env.agents})
    mine = {r.vehicle_id: r for r in env.vehicle_records}
    env.close()
    ref = parse_tripinfo(str(path))
    assert len(ref) > 100 and sorted(mine) == sorted(r.vehicle_id for r in ref)
    assert any(not r.finished for r in ref) and any(r.stops for r in ref)
    for r in ref:
        m = mine[r.vehicle_id]
        assert (m.vtype, m.depart, m.arrival, m.stops) == (r.vtype, r.depart, r.arrival, r.stops), r.vehicle_id
        for field in ("duration", "waiting_time", "time_loss", "route_length"):  # tripinfo prints 2 decimals
            assert getattr(m, field) == pytest.approx(getattr(r, field), abs=0.006), (r.vehicle_id, field)


def test_no_trip_records_when_disabled():
    """``vehicle_records=False``: no records, metrics from the lane counters, stops unknown (NaN)."""
    env = intersection_v0.parallel_env(episode_seconds=120, vehicle_records=False)
    env.reset(seed=0)
    while env.agents:
        _, _, _, _, infos = env.step({a: 0 for a in env.agents})
    info = infos[env.possible_agents[0]]
    em = info["episode_metrics"]
    assert env.vehicle_records == []
    assert em["vehicles"] == info["metrics"]["departed"] > 0
    assert math.isnan(em["stops_per_vehicle"])
    env.close()


def _episode(backend):
    env = intersection_v0.parallel_env(episode_seconds=240, backend=backend)
    env.reset(seed=5)
    k, rewards = 0, []
    while env.agents:
        k += 1
        _, r, _, _, infos = env.step({a: (k // 3) % env.action_space(a).n for a in env.agents})
        rewards.append(r)
    out = env.vehicle_records, infos["A0"]["episode_metrics"], rewards
    env.close()
    return out


def test_traci_backend_gives_the_same_records_metrics_and_rewards():
    recs_l, metrics_l, rewards_l = _episode("libsumo")
    recs_t, metrics_t, rewards_t = _episode("traci")
    assert len(recs_l) > 20 and recs_l == recs_t
    assert metrics_l == metrics_t and rewards_l == rewards_t
