"""PettingZoo compliance of every traffic-signal env (short episodes, real SUMO)."""

import numpy as np
import pytest
from pettingzoo import AECEnv, ParallelEnv
from pettingzoo.test import api_test, parallel_api_test
from pettingzoo.utils import parallel_to_aec
from pettingzoo.utils.wrappers import AssertOutOfBoundsWrapper, OrderEnforcingWrapper
from test_tsc_helpers import GRID2_NET, GRID2_ROU, SINGLE_NET, SINGLE_ROU

from forl_ma.envs import arterial_v0, grid_v0, intersection_v0, registry, tsc_v0

ENVS = {
    "intersection_v0": lambda: intersection_v0.parallel_env(episode_seconds=60),
    "arterial_v0": lambda: arterial_v0.parallel_env(episode_seconds=45),
    "grid_v0": lambda: grid_v0.parallel_env(episode_seconds=45),
    "tsc_single": lambda: tsc_v0.parallel_env(net_file=SINGLE_NET, route_file=SINGLE_ROU, episode_seconds=60),
    "tsc_2x2": lambda: tsc_v0.parallel_env(net_file=GRID2_NET, route_file=GRID2_ROU, episode_seconds=45),
}


@pytest.mark.parametrize("name", sorted(ENVS))
def test_parallel_api(name):
    env = ENVS[name]()
    try:
        parallel_api_test(env, num_cycles=30)
    finally:
        env.close()


@pytest.mark.parametrize("name", ["intersection_v0", "grid_v0", "tsc_single"])
def test_aec_api(name):
    env = parallel_to_aec(ENVS[name]())
    try:
        api_test(env, num_cycles=20)
    finally:
        env.close()


def test_module_conventions():
    for mod, name in [
        (intersection_v0, "intersection_v0"),
        (arterial_v0, "arterial_v0"),
        (grid_v0, "grid_v0"),
        (tsc_v0, "tsc_v0"),
    ]:
        assert mod.metadata["name"] == name
        assert mod.metadata["is_parallelizable"] is True
        assert "human" in mod.metadata["render_modes"]
        assert callable(mod.env) and callable(mod.parallel_env) and callable(mod.raw_env)
    for mod in (intersection_v0, grid_v0):
        par = mod.parallel_env(episode_seconds=9)
        assert isinstance(par, ParallelEnv) and par.metadata == mod.metadata
        raw = mod.raw_env(episode_seconds=9)  # PettingZoo: raw_env is the AEC env
        assert isinstance(raw, AECEnv)
        assert raw.possible_agents == par.possible_agents
        wrapped = mod.env(episode_seconds=9)  # with the standard wrappers: misuse is caught
        assert isinstance(wrapped, OrderEnforcingWrapper) and isinstance(wrapped.env, AssertOutOfBoundsWrapper)
        with pytest.raises(AssertionError, match="reset"):
            wrapped.step(0)
        for e in (par, raw, wrapped):
            e.close()
    for name in ["intersection_v0", "arterial_v0", "grid_v0", "tsc_v0"]:
        assert name in registry.ENV_MODULES


def test_intersection_spaces_and_infos():
    env = intersection_v0.parallel_env(episode_seconds=9)
    try:
        assert env.possible_agents == ["A0"]
        assert env.render_mode is None
        assert env.action_space("A0") is env.action_space("A0")
        assert env.observation_space("A0") is env.observation_space("A0")
        assert env.action_space("A0").n == 4
        # 4 phases + transition flag + time + 4 approaches + 12 lanes * 10 cells
        assert env.observation_space("A0").shape == (130,)
        assert env.observation_space("A0").dtype == np.float32
        obs, infos = env.reset(seed=0)
        assert env.observation_space("A0").contains(obs["A0"])
        info = infos["A0"]
        for key in ["sim_time", "reward_terms", "metrics", "green_phase"]:
            assert key in info
        assert "action_mask" not in info  # default timings never forbid an action
        assert info["sim_time"] == 0.0
        steps = 0
        while env.agents:
            obs, rew, term, trunc, infos = env.step({"A0": 0})
            steps += 1
            assert not term["A0"]
            assert set(infos["A0"]["reward_terms"]) == {"waiting", "braking", "co2"}
            assert all(v <= 0 for v in infos["A0"]["reward_terms"].values())
        assert steps == 3 and trunc["A0"]
        assert infos["A0"]["sim_time"] == 9.0
        em = infos["A0"]["episode_metrics"]
        for key in ["mean_waiting_time_s", "total_co2_kg", "stops_per_vehicle", "throughput", "teleports"]:
            assert key in em and np.isfinite(em[key])
    finally:
        env.close()


def test_multi_agent_envs_have_one_agent_per_light():
    for mod, agents in [(arterial_v0, ["A0", "B0", "C0"]), (grid_v0, ["A0", "A1", "B0", "B1"])]:
        env = mod.parallel_env(episode_seconds=3)
        try:
            assert env.possible_agents == agents
            assert all(env.action_space(a).n == 4 for a in agents)
        finally:
            env.close()


def test_tsc_v0_on_sumo_rl_networks():
    env = tsc_v0.parallel_env(net_file=SINGLE_NET, route_file=SINGLE_ROU, episode_seconds=30)
    try:
        assert env.possible_agents == ["t"]
        assert env.action_space("t").n == 2
        assert env.signals["t"].yellow_time == 2  # the network's own yellow
    finally:
        env.close()
    env = tsc_v0.parallel_env(net_file=GRID2_NET, route_file=GRID2_ROU, episode_seconds=30)
    try:
        assert len(env.possible_agents) == 4
    finally:
        env.close()


def test_traci_backend_runs_and_closes():
    env = intersection_v0.parallel_env(episode_seconds=30, backend="traci")
    try:
        env.reset(seed=0)
        pid = env.sim.pid
        assert pid is not None
        while env.agents:
            env.step({"A0": 2})
    finally:
        env.close()
    from test_tsc_helpers import pid_alive

    assert not pid_alive(pid)


def test_rgb_array_render_is_headless_top_down_picture():
    from forl_ma.envs import intersection_v0

    env = intersection_v0.parallel_env(render_mode="rgb_array", episode_seconds=60)
    try:
        env.reset(seed=0)
        for _ in range(10):
            env.step({a: 0 for a in env.agents})
        frame = env.render()
        assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
        assert frame.std() > 0  # not a blank image
        # signal colours appear: phase 0 gives some links green (the N-S through movement)
        greenish = (frame[..., 1] > 120) & (frame[..., 0] < 80) & (frame[..., 2] < 110)
        assert greenish.sum() > 10
    finally:
        env.close()
