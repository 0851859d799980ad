"""Probes on a third-party env with multi-dimensional observations: pettingzoo.sisl pursuit_v6
(8 pursuers, (7, 7, 3) observations) with a plain SB3 PPO policy. The policy is called with
the observation shape it was trained on (recording) and with flat rows (WMU / Q queries)."""

import numpy as np
import pytest
from stable_baselines3 import PPO

from forl_ma.agents.vec_env import ParallelVecEnv
from forl_ma.probes.policies import SB3Policy
from forl_ma.probes.recording import record_split

pursuit_v6 = pytest.importorskip("pettingzoo.sisl.pursuit_v6")


def make_env():
    return pursuit_v6.parallel_env(max_cycles=15)


def test_plain_ppo_on_pursuit_records_and_answers_flat_queries():
    venv = ParallelVecEnv([make_env])
    model = PPO("MlpPolicy", venv, n_steps=16, batch_size=64, n_epochs=1, seed=0)
    model.learn(16 * venv.num_envs)
    venv.close()
    env = make_env()
    data = record_split(env, {a: model for a in env.possible_agents}, 20, seed=0, progress=False)
    env.close()
    tr = data["pursuer_0"]
    assert set(data) == set(env.possible_agents)
    assert tr.obs.shape == (20, 7 * 7 * 3) and tr.actions.shape == (20,) and tr.probs.shape == (20, 5)
    policy = SB3Policy(model)
    flat = policy.act(tr.obs[:6])  # what WMU / the Lipschitz proxy send: flattened rows
    native = policy.act(tr.obs[:6].reshape(6, 7, 7, 3))
    np.testing.assert_array_equal(flat.actions, native.actions)
    np.testing.assert_array_equal(flat.actions, tr.actions[:6])  # deterministic recording = mode
    np.testing.assert_allclose(flat.probs, tr.probs[:6], rtol=1e-5)
