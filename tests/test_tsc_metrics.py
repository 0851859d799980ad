"""Episode metrics from per-vehicle records; group split; running metrics vs. SUMO."""

import math

import pytest

from forl_ma.envs import intersection_v0
from forl_ma.envs.tsc.metrics import VehicleRecord, parse_tripinfo, summarize, summarize_by

TRIPINFO = """<tripinfos>
    <tripinfo id="a" depart="0.00" arrival="50.00" duration="50.00" routeLength="500" waitingTime="10.00"
              waitingCount="1" timeLoss="12.00" vType="car"><emissions CO2_abs="200000.0"/></tripinfo>
    <tripinfo id="b" depart="5.00" arrival="-1" duration="30.00" routeLength="200" waitingTime="20.00"
              waitingCount="3" timeLoss="25.00" vType="glosa"><emissions CO2_abs="100000.0"/></tripinfo>
    <tripinfo id="c" depart="-1" arrival="-1" duration="0" waitingTime="0" waitingCount="0" vType="car"/>
</tripinfos>
"""


def test_parse_and_summarize_by_hand(tmp_path):
    path = tmp_path / "ti.xml"
    path.write_text(TRIPINFO)
    recs = parse_tripinfo(str(path))
    assert [r.vehicle_id for r in recs] == ["a", "b"]  # "c" never departed
    assert recs[1].finished is False and recs[0].co2_mg == 200000.0
    m = summarize(recs, teleports=2)
    assert m["vehicles"] == 2 and m["throughput"] == 1
    assert m["mean_waiting_time_s"] == 15.0
    assert m["stops_per_vehicle"] == 2.0
    assert m["total_co2_kg"] == pytest.approx(0.3)
    assert m["teleports"] == 2
    groups = summarize_by(recs, lambda r: r.vtype == "glosa")
    assert groups[True]["mean_waiting_time_s"] == 20.0 and groups[False]["mean_waiting_time_s"] == 10.0


def test_summarize_without_co2_and_empty():
    r = VehicleRecord("x", "car", 0, 10, 10, 2, 1, 3, None, 100)
    assert math.isnan(summarize([r])["total_co2_kg"])
    assert summarize([])["vehicles"] == 0


def test_episode_metrics_in_sumo():
    env = intersection_v0.parallel_env(episode_seconds=300, emissions_device=True)
    try:
        env.reset(seed=0)
        while env.agents:
            _, _, _, _, infos = env.step({"A0": 0})
        em = infos["A0"]["episode_metrics"]
        recs = env.vehicle_records
        assert em["vehicles"] == len(recs) == infos["A0"]["metrics"]["departed"]
        assert em["throughput"] == sum(r.finished for r in recs) == infos["A0"]["metrics"]["arrived"]
        assert em["mean_waiting_time_s"] > 0 and em["stops_per_vehicle"] > 0
        # device CO2 per vehicle vs. the per-lane per-second total: the same HBEFA model
        assert all(r.co2_mg is not None and r.co2_mg >= 0 for r in recs)
        assert sum(r.co2_mg > 0 for r in recs) >= len(recs) - 2  # just-departed cars may have 0
        lane_total = infos["A0"]["metrics"]["network_co2_kg"]
        assert em["total_co2_kg"] == pytest.approx(lane_total, rel=0.05)
    finally:
        env.close()


def test_lean_metrics_without_records():
    env = intersection_v0.parallel_env(episode_seconds=120, vehicle_records=False, co2="none")
    try:
        env.reset(seed=0)
        while env.agents:
            _, rew, _, _, infos = env.step({"A0": 0})
        em = infos["A0"]["episode_metrics"]
        assert em["vehicles"] > 0 and math.isnan(em["stops_per_vehicle"]) and math.isnan(em["total_co2_kg"])
        assert infos["A0"]["reward_terms"]["co2"] == 0.0
        assert env.vehicle_records == []
    finally:
        env.close()


def test_demand_profiles_change_traffic():
    counts = {}
    for demand in ["low", "high"]:
        env = intersection_v0.parallel_env(episode_seconds=300, demand=demand)
        try:
            env.reset(seed=0)
            while env.agents:
                _, _, _, _, infos = env.step({"A0": 0})
            counts[demand] = infos["A0"]["episode_metrics"]["vehicles"]
        finally:
            env.close()
    # 4 approaches x 150 vs 700 veh/h over 300 s: about 50 vs 233 vehicles
    assert 25 < counts["low"] < 80 and 170 < counts["high"] < 300
