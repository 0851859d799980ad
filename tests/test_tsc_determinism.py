"""Same seed → identical observations and rewards (separate processes: libsumo is one per process)."""

import subprocess
import sys

SCRIPT = r"""
import hashlib, sys
import numpy as np
from forl_ma.envs import {module}
env = {module}.parallel_env(episode_seconds=150)
obs, _ = env.reset(seed=int(sys.argv[1]))
rng = np.random.default_rng(0)
h = hashlib.sha256()
for a in env.possible_agents:
    h.update(obs[a].tobytes())
while env.agents:
    obs, rew, _, _, infos = env.step({{a: int(rng.integers(env.action_space(a).n)) for a in env.agents}})
    for a in env.possible_agents:
        h.update(obs[a].tobytes()); h.update(np.float64(rew[a]).tobytes())
env.close()
print(h.hexdigest())
"""


def run(module: str, seed: int) -> str:
    out = subprocess.run(
        [sys.executable, "-c", SCRIPT.format(module=module), str(seed)],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    return out.stdout.strip().splitlines()[-1]


def test_same_seed_same_trajectory_intersection():
    a, b, c = run("intersection_v0", 3), run("intersection_v0", 3), run("intersection_v0", 4)
    assert a == b
    assert a != c


def test_same_seed_same_trajectory_grid():
    assert run("grid_v0", 1) == run("grid_v0", 1)


def test_reset_without_seed_advances_and_reset_with_seed_repeats():
    from forl_ma.envs import intersection_v0

    env = intersection_v0.parallel_env(episode_seconds=60, seed=7)
    try:

        def rollout(seed=None):
            obs, _ = env.reset(seed=seed)
            total = 0.0
            while env.agents:
                obs, rew, _, _, _ = env.step({"A0": 0})
                total += rew["A0"]
            return total

        first = rollout()  # seed 7
        second = rollout()  # seed 8
        again = rollout(seed=7)
        assert first == again
        assert first != second
    finally:
        env.close()
