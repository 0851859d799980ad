"""Same seeds → the same GLOSA episode, in separate processes with different string-hash
seeds (libsumo holds one simulation per process; Python's set order depends on the hash seed,
so nothing in the fleet may iterate over an unordered collection when it commands SUMO)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

SCRIPT = r"""
import json, numpy as np
from forl_ma.forl import FoRLWrapper
from forl_ma.envs import intersection_v0
from forl_ma.glosa import attach_glosa
env = intersection_v0.parallel_env(seed=3, episode_seconds=240)
system = attach_glosa(env, {"penetration": 0.6, "seed": 5, "latency_s": 1.0})
w = FoRLWrapper(env, horizon=5, channel=system.channel, step_length=env.delta_t)
rng = np.random.default_rng(0)
_, infos = w.reset()
while w.agents:
    t = infos["A0"]["sim_time"]
    plan = [env.signals["A0"].fixed_time_green(t + 3 * k) for k in range(5)]
    plan[1:] = rng.integers(0, 4, 4).tolist()  # forecasts mostly wrong (seen through the 1 s latency)
    _, _, _, _, infos = w.step({"A0": np.array(plan)})
print(json.dumps({"stats": system.fleet.stats, "metrics": env.episode_metrics,
                  "equipped": sorted(v for v, e in system.fleet.equipped.items() if e)}))
w.close()
"""


def run(hash_seed: str) -> dict:
    env = {**os.environ, "PYTHONHASHSEED": hash_seed}
    out = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, env=env, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_same_seed_same_episode_across_processes():
    a, b = run("1"), run("2")
    assert a["stats"]["advised_vehicle_s"] > 0 and a["stats"]["wrong_forecast_s"] > 0
    assert a == b
