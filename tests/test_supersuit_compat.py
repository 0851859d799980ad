"""Users who vectorise with SuperSuit still get a working FoRL pipeline (without ``seed=``, which
SuperSuit's ConcatVecEnv lacks: see the README's SuperSuit note; forl-ma's own ParallelVecEnv has it)."""

import pytest

ss = pytest.importorskip("supersuit")

from forl_ma.forl import FoRLWrapper
from forl_ma.agents.forl_ppo import FoRLPPO
from forl_ma.envs import lunarlander_v0


def test_forl_wrapped_env_trains_through_supersuit_vec_env():
    env = FoRLWrapper(lunarlander_v0.parallel_env(), horizon=3, kappa=0.1)
    venv = ss.pettingzoo_env_to_vec_env_v1(env)
    venv = ss.concat_vec_envs_v1(venv, 2, num_cpus=0, base_class="stable_baselines3")
    model = FoRLPPO("MlpPolicy", venv, lam=0.5, n_steps=64, batch_size=64, n_epochs=1)
    model.learn(128)
    assert model.horizon == 3 and model.num_timesteps >= 128
    venv.close()
