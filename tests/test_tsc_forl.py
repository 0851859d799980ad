"""The FoRL wrapper on intersection_v0 and a short FoRL training run (team trainer)."""

import pytest
from pettingzoo.test import parallel_api_test

from forl_ma.envs import intersection_v0

forl_wrapper = pytest.importorskip("forl_ma.forl.wrapper")


def test_forl_wrapper_on_intersection():
    env = forl_wrapper.FoRLWrapper(
        intersection_v0.parallel_env(episode_seconds=60), horizon=3, kappa=0.1, step_length=3.0
    )
    try:
        parallel_api_test(env, num_cycles=25)
        obs, infos = env.reset(seed=0)
        assert env.action_space("A0").nvec.tolist() == [4, 4, 4]
        obs, rew, term, trunc, infos = env.step({"A0": [2, 2, 1]})
        assert infos["A0"]["sim_time"] == 3.0
    finally:
        env.close()


@pytest.mark.slow
def test_short_forl_training_run(tmp_path):
    training = pytest.importorskip("forl_ma.runs.training")
    from tests.configs import run_config

    cfg = run_config(
        env="intersection_v0",
        env_kwargs={"episode_seconds": 90},
        method="rc+lc",
        horizon=3,
        timesteps=128,
        n_envs=2,
        subprocess=True,
        net_arch=[32, 32],
        algo_kwargs={"n_steps": 32, "batch_size": 32, "n_epochs": 1},
    )
    run = training.train(cfg, tmp_path / "run", progress_bar=False, print_every_s=None)
    assert (run / "model.zip").exists()
