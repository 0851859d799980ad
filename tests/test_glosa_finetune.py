"""Fine-tuning under GLOSA (paper section 5): a trained signal policy continues learning on
envs where its announcements drive the GLOSA fleet, so the dynamics P' it learns from differ."""

from __future__ import annotations

import functools

import torch as th

from forl_ma.agents.vec_env import ParallelVecEnv
from forl_ma.envs.spec import build_env
from forl_ma.runs.training import load_run, save_model_atomic, train
from tests.configs import run_config

KW = dict(episode_seconds=60, reward_scale=0.01)


def test_finetune_forl_policy_under_glosa(tmp_path):
    cfg = run_config(
        env="intersection_v0",
        env_kwargs=KW,
        method="rc+lc",
        horizon=3,
        timesteps=64,
        seed=0,
        n_envs=1,
        subprocess=False,
        algo_kwargs=dict(n_steps=32, batch_size=32, n_epochs=1),
    )
    train(cfg, tmp_path / "base", progress_bar=False, print_every_s=None)
    config, model = load_run(tmp_path / "base")
    before = [p.detach().clone() for p in model.policy.parameters()]
    # episodes longer than the 64 fine-tuning steps, so the counters of this episode are read
    factory = functools.partial(
        build_env, config.env.replace(kwargs={"episode_seconds": 300}, glosa={"penetration": 1.0})
    )
    vec = ParallelVecEnv([factory], subprocess=False)
    try:
        model.set_env(vec)
        model.learn(64, reset_num_timesteps=False)
        # the training env really ran GLOSA on the announcements of the policy being trained
        raw = vec.get_attr("unwrapped")[0]
        assert raw.glosa.fleet.stats["advised_vehicle_s"] > 0
        assert raw.glosa.channel.last_published["A0"] > 0
        assert raw.glosa.publishers["A0"].published == 0  # the FoRL wrapper announced, not "auto"
    finally:
        vec.close()
    assert model.num_timesteps == 128
    after = list(model.policy.parameters())
    assert any(not th.equal(a, b) for a, b in zip(after, before))
    save_model_atomic(model, tmp_path / "ft.zip")
    assert (tmp_path / "ft.zip").stat().st_size > 0
