"""Mixed teams: trained agents beside partners acting from a given policy inside the env runner."""

import functools
import json

import numpy as np
import pytest
from stable_baselines3 import PPO

from forl_ma.agents.partners import FromEnv, RandomPartner
from forl_ma.agents.vec_env import ParallelVecEnv, WorkerError
from forl_ma.envs import make_parallel_env
from forl_ma.envs.tsc.controllers import MaxPressureController
from forl_ma.runs.training import load_run, train
from forl_ma.testing.toy_envs import ToyEnv
from tests.configs import run_config


def _toy():
    return ToyEnv(length=5, agents=("d0", "d1", "c0"))


def scripted(obs, info):
    """A partner for ToyEnv's Box agent: a fixed function of its observation."""
    return np.array([obs[0] / 10.0, -0.25], np.float32)


def _partner_actions(venv, agent="c0"):
    return [[step[agent] for step in received] for received in venv.get_attr("received", indices=None)[::2]]


@pytest.mark.parametrize("subprocess", [False, True])
def test_scripted_partner_acts_in_the_runner_and_only_trained_agents_are_slots(subprocess):
    venv = ParallelVecEnv([_toy, _toy], subprocess=subprocess, partners={"c0": scripted})
    assert venv.num_envs == 4 and [a for _, a in venv.slot_agents] == ["d0", "d1", "d0", "d1"]
    grouping = json.loads(json.dumps(venv.grouping()))
    assert grouping["groups"] == {"agents": ["d0", "d1"]} and grouping["partners"]["c0"].endswith(".scripted")
    model = PPO("MlpPolicy", venv, n_steps=32, batch_size=64, n_epochs=1, seed=0)
    model.learn(256)
    for received in _partner_actions(venv):
        assert len(received) >= 32
        for t, action in enumerate(received):  # obs[0] seen before step t+1 is t (mod episode)
            np.testing.assert_allclose(action, [(t % 5) / 10.0, -0.25])
    venv.close()


def test_random_partner_is_seeded_per_copy_and_reproducible():
    def rollout():
        venv = ParallelVecEnv([_toy, _toy], partners={("c0",): "random"})
        venv.seed(11)
        venv.reset()
        for _ in range(4):
            venv.step(np.zeros(4, dtype=int))
        acts = [[step["c0"] for step in r] for r in venv.get_attr("received", indices=[0, 2])]
        venv.close()
        return np.array(acts)

    a, b = rollout(), rollout()
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a[0], a[1])  # copy 1 resets with seed + 1
    assert np.all(np.abs(a) <= 1.0)
    assert RandomPartner(ToyEnv().action_space("d"), seed=0).act(None, {"action_mask": np.array([0, 0, 1])}) == 2


def _solo_c0():
    return ToyEnv(length=5, agents=("c0",))


def test_model_and_run_folder_partners_act_deterministically(tmp_path):
    run = train(
        run_config(
            method="ppo",
            env=_solo_c0,
            timesteps=16,
            n_envs=1,
            seed=1,
            algo_kwargs=dict(n_steps=16, batch_size=16, n_epochs=1),
        ),
        tmp_path / "run",
        print_every_s=None,
    )
    _, partner = load_run(run)  # a forl-ma run folder: safetensors, read without unpickling
    for spec in (partner, str(run)):
        venv = ParallelVecEnv([_toy], partners={"c0": spec})
        venv.reset()
        for _ in range(3):
            venv.step(np.zeros(2, dtype=int))
        (received,) = venv.get_attr("received", indices=[0])
        seen = np.array([0.0, 0.0], np.float32)  # what c0 observed before each step
        for t, step in enumerate(received):
            expected, _ = partner.predict(seen, deterministic=True)
            np.testing.assert_allclose(step["c0"], expected, rtol=1e-6)
            seen = np.array([t + 1, np.sum(step["c0"])], np.float32)
        venv.close()


def test_partner_errors_name_the_agent():
    with pytest.raises(ValueError, match="neither trained nor given a partner"):
        ParallelVecEnv([_toy], agents=["d0"], partners={"c0": scripted})
    with pytest.raises(ValueError, match="partner agents \\['x'\\]"):
        ParallelVecEnv([_toy], partners={"x": scripted, "c0": scripted})
    with pytest.raises(TypeError, match="partner for agent 'c0'"):
        ParallelVecEnv([_toy], partners={"c0": 3})
    with pytest.raises(ValueError, match="duplicate trained agents"):
        ParallelVecEnv([_toy], agents=["d0", "d0"], partners={"c0": scripted, "d1": "random"})
    with pytest.raises(ValueError, match="agents=\\[\\] leaves nothing"):
        ParallelVecEnv([_toy], agents=[])
    other = PPO("MlpPolicy", ParallelVecEnv([lambda: ToyEnv(agents=("d0",))]), n_steps=16, batch_size=16)
    with pytest.raises(ValueError, match="partner policy for agent 'c0' was trained on"):
        ParallelVecEnv([_toy], partners={"c0": other})


def max_pressure(env, agent):
    return MaxPressureController(env.signals[agent])


def test_scripted_signal_beside_trained_lights_in_worker_processes():
    f = functools.partial(make_parallel_env, "arterial_v0", episode_seconds=60)
    venv = ParallelVecEnv([f], subprocess=True, partners={"B0": FromEnv(max_pressure)})
    try:
        assert [a for _, a in venv.slot_agents] == ["A0", "C0"]
        venv.reset()
        for _ in range(3):
            _, _, _, infos = venv.step(np.zeros(2, dtype=int))
        assert [i["agent"] for i in infos] == ["A0", "C0"]
    finally:
        venv.close()
    with pytest.raises(WorkerError, match="partner agents"):
        ParallelVecEnv([f], subprocess=True, partners={"B9": "random"})
