"""PettingZoo API compliance of the one-agent adapters and the FoRL wrapper on them and on
PettingZoo environments the project did not write (SISL pursuit: discrete, multiwalker: continuous)."""

import numpy as np
import pytest
from pettingzoo import AECEnv
from pettingzoo.test import api_test, parallel_api_test
from pettingzoo.utils import parallel_to_aec

from forl_ma.envs import highway_v0, lunarlander_v0
from forl_ma.forl import FoRLWrapper

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")


def make_env(name):
    if name == "lunarlander":
        return lunarlander_v0.parallel_env()
    if name == "highway_cont":
        return highway_v0.parallel_env(continuous=True, config={"duration": 5})
    if name == "highway_disc":
        return highway_v0.parallel_env(continuous=False, config={"duration": 5})
    if name == "pursuit":
        from pettingzoo.sisl import pursuit_v6

        return pursuit_v6.parallel_env(max_cycles=25)
    if name == "multiwalker":
        from pettingzoo.sisl import multiwalker_v10

        return multiwalker_v10.parallel_env(max_cycles=25)
    raise ValueError(name)


CYCLES = {"lunarlander": 200, "highway_cont": 8, "highway_disc": 8, "pursuit": 30, "multiwalker": 30}
OURS = ["lunarlander", "highway_cont", "highway_disc"]
ALL = OURS + ["pursuit", "multiwalker"]


@pytest.mark.parametrize("name", OURS)
def test_raw_env_parallel_and_aec_api(name):
    parallel_api_test(make_env(name), num_cycles=CYCLES[name])
    api_test(parallel_to_aec(make_env(name)), num_cycles=CYCLES[name])


@pytest.mark.parametrize("feedback", [True, False])
@pytest.mark.parametrize("name", ALL)
def test_wrapped_env_parallel_and_aec_api(name, feedback):
    wrap = lambda: FoRLWrapper(make_env(name), horizon=3, kappa=0.1, beta=0.5, feedback=feedback)
    parallel_api_test(wrap(), num_cycles=CYCLES[name])
    api_test(parallel_to_aec(wrap()), num_cycles=CYCLES[name])


def test_module_style_and_render_rgb_array():
    for mod in (lunarlander_v0, highway_v0):
        assert isinstance(mod.raw_env(), AECEnv) and mod.metadata["name"] == mod.NAME
        api_test(mod.env(), num_cycles=5)
        env = mod.parallel_env(render_mode="rgb_array")
        assert env.metadata["name"] == mod.NAME and env.metadata["name"].endswith("_v0")
        assert env.observation_space("agent_0") is env.observation_space("agent_0")
        assert env.action_space("agent_0") is env.action_space("agent_0")
        env.reset(seed=0)
        frame = env.render()
        assert frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8
        env.close()
    assert lunarlander_v0.env().metadata["name"] == "lunarlander_v0"


def test_adapter_passes_termination_truncation_and_seed_through():
    a, b = lunarlander_v0.parallel_env(), lunarlander_v0.parallel_env()
    oa, _ = a.reset(seed=3)
    ob, _ = b.reset(seed=3)
    np.testing.assert_array_equal(oa["agent_0"], ob["agent_0"])
    terminated = False
    for _ in range(2000):  # always firing the main engine ends the episode by termination
        _, _, term, trunc, _ = a.step({"agent_0": 2})
        if term["agent_0"] or trunc["agent_0"]:
            terminated = term["agent_0"]
            break
    assert a.agents == []
    assert terminated
    hw = highway_v0.parallel_env(continuous=False, config={"duration": 2})
    hw.reset(seed=0)
    for _ in range(50):
        _, _, term, trunc, _ = hw.step({"agent_0": 1})
        if term["agent_0"] or trunc["agent_0"]:
            break
    assert trunc["agent_0"] or term["agent_0"]
    assert hw.observation_space("agent_0").shape == (25,)
    with pytest.raises(KeyError, match="agent_0"):
        a.reset(seed=0)
        a.step({"agent_7": 0})
