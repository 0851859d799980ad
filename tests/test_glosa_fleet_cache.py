"""The fleet reads SUMO once per vehicle and lane, not once per vehicle and second: what it
caches must equal what SUMO says every second (distance to the stop line bit for bit, the
next light and link), and vehicles past the last light are left alone; benchmarks/glosa_speed.py
summarises its rounds as in-round ratios."""

from __future__ import annotations

import importlib.util
from pathlib import Path

from forl_ma.envs import intersection_v0
from forl_ma.glosa import attach_glosa

ROOT = Path(__file__).resolve().parents[1]


def test_cached_next_light_equals_sumo_every_second():
    env = intersection_v0.parallel_env(seed=4, episode_seconds=300, sumo_programs={"A0": "static"})
    system = attach_glosa(env, {"penetration": 1.0, "seed": 1})
    fleet = system.fleet
    checked = {"exact": 0, "beyond": 0, "none": 0, "left": 0}

    def check(e):  # runs after the fleet's own listener, in the same second
        veh = e.conn.vehicle
        for vid, nc in fleet._next.items():
            if vid not in fleet._active or veh.getLaneID(vid) != nc[0]:
                continue
            nxt = veh.getNextTLS(vid)
            if nc[1] is None:
                assert not nxt
                checked["none"] += 1
                continue
            assert (nxt[0][0], nxt[0][1]) == (nc[1], nc[2])
            if nc[3] is not None:  # distance = lane length - position, the same float as SUMO's
                assert nc[3] - veh.getLanePosition(vid) == nxt[0][2]
                checked["exact"] += 1
            else:
                checked["beyond"] += 1
        for vid in veh.getIDList():  # equipped vehicles the fleet no longer looks at
            if fleet.equipped.get(vid) and vid not in fleet._active:
                assert not veh.getNextTLS(vid) and vid not in fleet.controlled
                checked["left"] += 1

    env.add_step_listener(check)
    _, infos = env.reset()
    while env.agents:
        _, _, _, _, infos = env.step({a: int(infos[a]["green_phase"]) for a in env.agents})
    assert checked["exact"] > 1000 and checked["beyond"] > 100 and checked["left"] > 100
    assert fleet.stats["advised_vehicle_s"] > 0
    env.close()


def test_speed_benchmark_summary_uses_in_round_ratios():
    spec = importlib.util.spec_from_file_location("glosa_speed", ROOT / "benchmarks" / "glosa_speed.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    rows = []
    for k, (none, ours) in enumerate([(1000.0, 600.0), (500.0, 400.0), (2000.0, 1000.0)]):
        for mode, s in (("none", none), ("default", ours)):
            rows.append({"net": "n", "round": k, "mode": mode, "sim_s_per_wall_s": s, "sim_s_per_cpu_s": 2 * s})
    (line,) = mod.summarise(rows)
    assert line["mode"] == "default" and line["rounds"] == 3
    assert line["ratio_wall"] == 0.6 and line["ratio_wall_min"] == 0.5  # median of 0.6, 0.8, 0.5
    assert line["ratio_cpu"] == 0.6 and line["none_wall"] == 1000.0
    assert "| n | default | 3 |" in mod.markdown([line])
