"""All lights measured and observed at once give what one light at a time gives, bit for bit.

The env reads every incoming lane once per decision for all lights and builds all observations
in one numpy pass (:meth:`~forl_ma.envs.tsc.observations.DefaultObservation.observe_all`). On
RESCO's cologne8 (8 lights of 6 different shapes, heavy traffic) every decision's observations,
rewards and infos equal those of an env that reads and observes each light on its own.
"""

import hashlib
import importlib.util
import random

import numpy as np
import pytest

from forl_ma.envs import tsc_v0

pytestmark = pytest.mark.skipif(
    importlib.util.find_spec("sumo_rl") is None, reason="sumo-rl (the 'resco' extra) is not installed"
)


def _episode(one_at_a_time: bool) -> list:
    env = tsc_v0.parallel_env(scenario="resco_cologne8", episode_seconds=150, delta_t=5, yellow_time=3, min_green=5)
    if one_at_a_time:
        fn = env.observation_fn
        env.observation_fn = lambda sig, m: fn(sig, m)  # no observe_all: one call per light
    out = []
    try:
        obs, infos = env.reset(seed=3)
        if one_at_a_time:
            env._sampler._batched = [False] * len(env._sampler.signals)  # each light reads its own lanes
        rng = random.Random(3)
        while True:
            digest = hashlib.sha256(b"".join(obs[a].tobytes() for a in sorted(obs))).hexdigest()
            plain = {
                a: {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in infos[a].items()} for a in infos
            }
            out.append((digest, plain))
            if not env.agents:
                break
            acts = {a: rng.choice(np.flatnonzero(infos[a]["action_mask"]).tolist()) for a in env.agents}
            obs, rewards, _, _, infos = env.step(acts)
            out.append(sorted(rewards.items()))
    finally:
        env.close()
    return out


def test_batched_reads_and_observations_equal_one_light_at_a_time():
    batched, single = _episode(False), _episode(True)
    assert len(batched) == len(single) > 40
    moving = [info for _, infos in batched[::2] for info in infos.values() if sum(info["incoming_vehicles"]) > 0]
    assert len(moving) > 20  # the comparison saw traffic
    for t, (b, s) in enumerate(zip(batched, single)):
        assert b == s, f"entry {t}"
