"""Hooks for GLOSA/channels: per-second listeners, vehicle control, SPaT description, picklable factory."""

import pickle
from functools import partial

import numpy as np

from forl_ma.envs import intersection_v0


def test_step_listener_called_every_second_and_can_steer_vehicles():
    env = intersection_v0.parallel_env(episode_seconds=60, demand=600)
    try:
        times, slowed = [], set()

        def listener(e):
            times.append(e.sim_time)
            for vid in e.conn.vehicle.getIDList():  # the GLOSA fleet's access path
                if vid not in slowed:
                    e.conn.vehicle.setSpeed(vid, 5.0)
                    slowed.add(vid)

        resets = []
        env.add_reset_listener(lambda e: resets.append(e.sim_time))
        assert env.add_step_listener(listener) is listener
        _, infos = env.reset(seed=0)
        for _ in range(5):
            _, _, _, _, infos = env.step({"A0": 0})
        assert times == [float(t) for t in range(1, 16)]
        assert infos["A0"]["sim_time"] == 15.0 and resets == [0.0]
        assert slowed
        speeds = [env.conn.vehicle.getSpeed(v) for v in env.conn.vehicle.getIDList()]
        assert speeds and max(speeds) <= 5.0 + 1e-6
        env.remove_step_listener(listener)
        env.step({"A0": 0})
        assert len(times) == 15
    finally:
        env.close()


def test_static_description_for_spat():
    """What a SPaT builder reads from a light: link index -> incoming lane, program, timings."""
    env = intersection_v0.parallel_env(episode_seconds=60)
    try:
        sig = env.signals["A0"]
        assert len(sig.link_lanes) == len(sig.green_phases[0]) == 16
        assert all(ln in sig.incoming_lanes for ln in sig.link_lanes)
        assert [p.duration for p in sig.fixed_program] == [27, 3, 12, 3, 27, 3, 12, 3]
        assert (sig.yellow_time, sig.all_red_time) == (3, 0)
    finally:
        env.close()


def test_factory_is_picklable_and_builds_in_a_fresh_process():
    import multiprocessing as mp

    factory = partial(intersection_v0.parallel_env, episode_seconds=30, seed=3)
    pickle.loads(pickle.dumps(factory))
    ctx = mp.get_context("spawn")
    with ctx.Pool(2) as pool:  # two libsumo sims at once: one per process
        results = pool.map(_rollout, [factory, factory])
    assert results[0] == results[1]


def _rollout(factory):
    env = factory()
    try:
        obs, _ = env.reset()
        total = 0.0
        while env.agents:
            obs, rew, _, _, _ = env.step({"A0": 1})
            total += rew["A0"]
        return round(total, 6), float(np.sum(obs["A0"]))
    finally:
        env.close()
