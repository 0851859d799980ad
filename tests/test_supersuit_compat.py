"""Users who vectorise with SuperSuit still get a working FoRL pipeline, with the limits the
README states (no ``seed()``, no ``TimeLimit.truncated``, reset infos on done steps); forl-ma's
own ParallelVecEnv has none of them."""

import numpy as np
import pytest

from forl_ma.agents.forl_ppo import FoRLPPO
from forl_ma.envs import lunarlander_v0
from forl_ma.forl import FoRLWrapper
from forl_ma.testing.toy_envs import ToyEnv

ss = pytest.importorskip("supersuit")


def test_forl_wrapped_env_trains_through_supersuit_vec_env():
    env = FoRLWrapper(lunarlander_v0.parallel_env(), horizon=3, kappa=0.1)
    venv = ss.pettingzoo_env_to_vec_env_v1(env)
    venv = ss.concat_vec_envs_v1(venv, 2, num_cpus=0, base_class="stable_baselines3")
    model = FoRLPPO("MlpPolicy", venv, lam=0.5, n_steps=64, batch_size=64, n_epochs=1)
    model.learn(128)
    assert model.horizon == 3 and model.num_timesteps >= 128
    venv.close()


def test_supersuit_limits_stated_in_the_readme():
    venv = ss.concat_vec_envs_v1(
        ss.pettingzoo_env_to_vec_env_v1(ToyEnv(length=2, agents=("d0", "d1"))),
        1,
        num_cpus=0,
        base_class="stable_baselines3",
    )
    with pytest.raises(AttributeError, match="seed"):
        venv.seed(0)
    venv.reset()
    venv.step(np.zeros(2, dtype=int))
    _, _, dones, infos = venv.step(np.zeros(2, dtype=int))  # ToyEnv truncates here
    assert dones.all()
    assert "TimeLimit.truncated" not in infos[0] and "episode" not in infos[0]
    assert infos[0]["sim_time"] == 0.0  # the reset's info, not the final step's (6.0)
    venv.close()
