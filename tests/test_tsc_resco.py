"""RESCO's scenarios by name, read from the installed sumo-rl package (optional extra)."""

import importlib.util
import os
import warnings

import pytest

from forl_ma.envs import tsc_v0
from forl_ma.envs.tsc import resco
from forl_ma.envs.tsc.insertion import EmptyEpisodeWarning

HAVE_SUMO_RL = importlib.util.find_spec("sumo_rl") is not None
needs_sumo_rl = pytest.mark.skipif(not HAVE_SUMO_RL, reason="sumo-rl (the 'resco' extra) is not installed")

#: RESCO's map_config.py: (begin [s], end [s], step_length [s], yellow_length [s], route file)
RESCO_MAP_CONFIG = {
    "grid4x4": (0, 3600, 10, 3, "grid4x4_1.rou.xml"),
    "arterial4x4": (0, 3600, 5, 2, "arterial4x4_1.rou.xml"),
    "cologne1": (25200, 28800, 10, 3, "cologne1.rou.xml"),
    "cologne3": (25200, 28800, 10, 3, "cologne3.rou.xml"),
    "cologne8": (25200, 28800, 10, 3, "cologne8.rou.xml"),
    "ingolstadt1": (57600, 61200, 10, 3, "ingolstadt1.rou.xml"),
    "ingolstadt7": (57600, 61200, 10, 3, "ingolstadt7.rou.xml"),
    "ingolstadt21": (57600, 61200, 10, 3, "ingolstadt21.rou.xml"),
}


@needs_sumo_rl
@pytest.mark.parametrize("name", sorted(RESCO_MAP_CONFIG))
def test_scenarios_resolve_to_resco_definitions(name):
    begin, end, step, yellow, route = RESCO_MAP_CONFIG[name]
    s = resco.resco_settings(f"resco_{name}")
    assert (s["begin_seconds"], s["episode_seconds"], s["delta_t"], s["yellow_time"]) == (
        begin,
        end - begin,
        step,
        yellow,
    )
    assert s["time_to_teleport"] == -1
    assert os.path.basename(s["route_file"]) == route and os.path.basename(s["net_file"]) == f"{name}.net.xml"
    nets = importlib.util.find_spec("sumo_rl").submodule_search_locations[0]
    assert s["net_file"] == os.path.join(nets, "nets", "RESCO", name, f"{name}.net.xml")  # read in place
    assert os.path.isfile(s["net_file"]) and os.path.isfile(s["route_file"])


@needs_sumo_rl
def test_scenario_begins_at_resco_begin_time_and_inserts_vehicles():
    env = tsc_v0.parallel_env(scenario="resco_cologne1", episode_seconds=60)
    try:
        _, infos = env.reset(seed=0)
        assert env.sim_time == 25200
        agent = env.possible_agents[0]
        with warnings.catch_warnings():
            warnings.simplefilter("error", EmptyEpisodeWarning)
            while env.agents:
                _, _, _, _, infos = env.step({agent: infos[agent]["green_phase"]})
        assert infos[agent]["sim_time"] == 25260
        assert infos[agent]["episode_metrics"]["vehicles"] > 10
    finally:
        env.close()


@needs_sumo_rl
def test_the_net_without_its_begin_time_warns_of_an_empty_episode():
    s = resco.resco_settings("resco_cologne1")
    env = tsc_v0.parallel_env(net_file=s["net_file"], route_file=s["route_file"], episode_seconds=60)
    try:
        _, infos = env.reset(seed=0)
        agent = env.possible_agents[0]
        with pytest.warns(EmptyEpisodeWarning, match="RESCO's cologne maps at 25200 s"):
            while env.agents:
                _, _, _, _, infos = env.step({agent: 0})
        assert infos[agent]["episode_metrics"]["mean_waiting_time_s"] == 0.0
    finally:
        env.close()


def test_overrides_and_unknown_names():
    with pytest.raises(ValueError, match="unknown scenario 'resco_paris'.*resco_cologne8"):
        tsc_v0.parallel_env(scenario="resco_paris")
    if HAVE_SUMO_RL:
        env = tsc_v0.parallel_env(scenario="resco_grid4x4", delta_t=5, episode_seconds=100)
        try:
            assert (env.delta_t, env.episode_seconds, len(env.possible_agents)) == (5, 100, 16)
        finally:
            env.close()


def test_missing_sumo_rl_names_the_extra(monkeypatch):
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "sumo_rl" else real(name, *a))
    with pytest.raises(ModuleNotFoundError, match=r"forl-ma\[resco\]"):
        tsc_v0.parallel_env(scenario="resco_cologne8")
