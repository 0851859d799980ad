"""TrafficConfig (frozen, validated), the observation/reward registry, the generated XML."""

from __future__ import annotations

import dataclasses
import math
import pickle
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from forl_ma.envs import intersection_v0
from forl_ma.envs.tsc.components import register_reward, resolve_observation, resolve_reward
from forl_ma.envs.tsc.config import TrafficConfig
from forl_ma.envs.tsc.observations import DefaultObservation
from forl_ma.envs.tsc.rewards import PaperReward
from forl_ma.envs.tsc.scenario_files import ACTUATED_PROGRAM_ID
from forl_ma.envs.tsc.sumo_command import sumo_command

NET, ROU = intersection_v0.NET_FILE, intersection_v0.ROUTE_FILE


def double_waiting(terms, measurement):
    """A reward named by import path in the tests."""
    return 2.0 * terms["waiting"]


def test_config_is_frozen_picklable_and_the_env_builds_it_from_keywords():
    env = intersection_v0.parallel_env(delta_t=5, reward_weights={"waiting": 2.0}, co2="none")
    try:
        cfg = env.config
        assert (cfg.delta_t, cfg.co2, dict(cfg.reward_weights)) == (5, "none", {"waiting": 2.0})
        assert cfg.net_file == NET and env.delta_t == 5
        with pytest.raises(dataclasses.FrozenInstanceError):
            cfg.delta_t = 3
        with pytest.raises(TypeError):
            cfg.reward_weights["co2"] = 1.0
        assert pickle.loads(pickle.dumps(cfg)) == cfg
    finally:
        env.close()


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(reward_scale=math.nan), r"reward_scale must be finite"),
        (dict(reward_weights={"waiting": math.inf}), r"reward_weights.waiting must be finite"),
        (dict(obs_distance_m=math.nan), r"obs_distance_m must be finite"),
        (dict(time_to_teleport=-math.inf), r"time_to_teleport must be finite"),
        (dict(demand={"e": math.nan}), r"demand.e must be finite"),
        (dict(episode_seconds=0), r"episode_seconds must be a positive integer"),
        (dict(warmup_seconds=1.5), r"warmup_seconds"),
        (dict(co2="some"), r"co2 must be one of"),
        (dict(sumo_programs={"A0": "smart"}), r"sumo_programs\['A0'\] must be one of"),
        (dict(emissions_device=True, vehicle_records=False), r"needs vehicle_records"),
    ],
)
def test_bad_settings_rejected_before_anything_runs(kwargs, match):
    with pytest.raises(ValueError, match=match):
        TrafficConfig(net_file=NET, route_file=ROU, **kwargs)
    with pytest.raises(ValueError, match=match):
        intersection_v0.parallel_env(**kwargs)


def test_unknown_keyword_and_config_plus_keywords_are_errors():
    with pytest.raises(TypeError, match="unknown keyword arguments \\['nosuch'\\]"):
        intersection_v0.parallel_env(nosuch=1)
    cfg = TrafficConfig(net_file=NET, route_file=ROU)
    from forl_ma.envs.tsc import TSCParallelEnv

    with pytest.raises(TypeError, match="not both"):
        TSCParallelEnv(config=cfg, delta_t=5)


def test_observation_and_reward_by_name_import_path_or_object():
    cfg = TrafficConfig(net_file=NET, route_file=ROU, obs_distance_m=50.0, reward_scale=0.5)
    obs = resolve_observation("default", cfg)
    assert isinstance(obs, DefaultObservation) and obs.obs_distance_m == 50.0
    paper = resolve_reward("paper", cfg)
    assert isinstance(paper, PaperReward) and paper({"waiting": -4.0, "braking": 0.0, "co2": -10.0}, None) == -2.5
    assert resolve_reward(f"{__name__}:double_waiting", cfg) is double_waiting
    with pytest.raises(ValueError, match="unknown reward 'nope'; registered: \\['paper'"):
        resolve_reward("nope", cfg)
    with pytest.raises(ValueError, match="cannot import"):
        resolve_reward("no_such_module_xyz:fn", cfg)
    with pytest.raises(TypeError, match="space"):
        resolve_observation(double_waiting, cfg)
    register_reward("test_double_waiting", lambda c: double_waiting)
    assert resolve_reward("test_double_waiting", cfg) is double_waiting


def test_named_reward_drives_the_env():
    rewards = {}
    for spec in ("paper", f"{__name__}:double_waiting"):
        env = intersection_v0.parallel_env(episode_seconds=30, reward=spec, co2="none")
        try:
            env.reset(seed=0)
            while env.agents:
                _, r, _, _, infos = env.step({"A0": 0})
            rewards[spec] = (r["A0"], infos["A0"]["reward_terms"])
        finally:
            env.close()
    (r_paper, t1), (r_double, t2) = rewards["paper"], rewards[f"{__name__}:double_waiting"]
    assert t1 == t2 and t1["waiting"] < 0
    assert r_double == 2.0 * t2["waiting"] and r_paper == t1["waiting"] + t1["braking"] + 0.1 * t1["co2"]


def test_generated_files_are_xml_and_the_command_line_uses_them():
    env = intersection_v0.parallel_env(
        demand=300, sumo_programs={"A0": "actuated"}, episode_seconds=30, sumo_args=["--step-length", "1"]
    )
    try:
        routes = ET.parse(env.route_file).getroot()
        assert routes.tag == "routes" and routes.find("vType").get("id") == "car"
        assert {f.get("probability") for f in routes.iter("flow")} and all(
            float(f.get("end")) <= 30 for f in routes.iter("flow")
        )
        add = env.files.additional_files[-1]
        logic = ET.parse(add).getroot().find("tlLogic")
        assert logic.get("programID") == ACTUATED_PROGRAM_ID and logic.get("type") == "actuated"
        greens = [p for p in logic.iter("phase") if p.get("minDur") is not None]
        assert len(greens) == env.signals["A0"].n_green
        cmd = sumo_command(env.config, env.files, seed=7)
        assert cmd[cmd.index("-r") + 1] == env.route_file and cmd[cmd.index("-a") + 1] == add
        assert cmd[cmd.index("--seed") + 1] == "7" and cmd[-2:] == ["--step-length", "1"]
        env.reset(seed=0)
        env.step({"A0": 0})
        env.close()  # removes the generated files; a reset re-creates them
        env.reset(seed=0)
        assert np.isfinite(env.step({"A0": 0})[1]["A0"])
    finally:
        env.close()
