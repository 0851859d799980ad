"""Training end to end on LunarLander at tiny budgets: runs, run folders, save/load, CLI."""

import json

import numpy as np
import pytest
import torch as th

from forl_ma.agents.forl_ppo import FoRLA2C, FoRLPPO
from forl_ma.cli import main as cli_main
from forl_ma.runs.config import ConfigError
from forl_ma.runs.evaluation import evaluate_policy
from forl_ma.runs.training import build_vec_env, load_run, train
from tests.configs import run_config

TINY = dict(n_envs=2, algo_kwargs=dict(n_steps=128, batch_size=64, n_epochs=2))


def test_rc_lc_training_run_folder_and_metrics(tmp_path):
    cfg = run_config(method="rc+lc", horizon=3, kappa=0.1, lam=0.5, timesteps=512, **TINY)
    run = train(cfg, tmp_path / "run", print_every_s=None)
    files = {p.name for p in run.iterdir()}
    assert {"config.json", "run.json", "metrics.csv", "metrics.json", "model.zip", "tb"} <= files
    assert not [f for f in files if f.endswith(".tmp") or f.startswith(".")]
    status = json.loads((run / "run.json").read_text())
    assert status["status"] == "completed" and status["timesteps"] >= 512 and status["steps_per_s"] > 0
    rows = json.loads((run / "metrics.json").read_text())
    last = rows[-1]
    for key in ("IF_2", "IF_3", "entropy_executed", "forecast_loss", "steps_per_s"):
        assert key in last, key
    assert 0.0 <= last["IF_3"] <= last["IF_2"] <= 1.0
    assert json.loads((run / "config.json").read_text())["env"]["forecast"]["kappa"] == 0.1
    with pytest.raises(FileExistsError):
        train(cfg, run)


def test_method_fills_its_own_weights_and_rejects_contradicting_ones():
    assert run_config(method="rc", kappa=0.3).loss.lam == 0.0
    assert run_config(method="lc", lam=0.7).forecast.kappa == 0.0
    ppo = run_config(method="ppo")
    assert (ppo.forecast, ppo.loss, ppo.forl) == (None, None, False)
    with pytest.raises(ConfigError, match="'lc' trains with κ = 0"):
        run_config(method="lc", kappa=0.3)
    with pytest.raises(ConfigError, match="'rc' trains with λ = 0"):
        run_config(method="rc", lam=0.7)
    with pytest.raises(ConfigError, match="ppo"):
        run_config(method="ppo", kappa=0.1)
    with pytest.raises(ValueError, match="method"):
        run_config(method="dqn")
    with pytest.raises(ValueError, match="unknown env"):
        run_config(env="nowhere_v0")


def test_save_load_round_trip_gives_identical_actions(tmp_path):
    cfg = run_config(method="lc", horizon=4, lam=1.0, timesteps=256, **TINY)
    run = train(cfg, tmp_path / "r", print_every_s=None)
    config, loaded = load_run(run)
    assert isinstance(loaded, FoRLPPO) and loaded.horizon == 4 and loaded.lam == 1.0
    venv = build_vec_env(config)
    obs = venv.reset()
    venv.close()
    fresh = FoRLPPO.load(run / "model.zip")
    a1, _ = loaded.predict(obs, deterministic=True)
    a2, _ = fresh.predict(obs, deterministic=True)
    np.testing.assert_array_equal(a1, a2)
    assert a1.shape == (2, 4)


@pytest.mark.parametrize("algo_cls", [FoRLPPO, FoRLA2C])
def test_lc_update_teaches_forecast_heads_the_executed_actions(algo_cls):
    """Fill a rollout whose executed actions are always 2 and run the trainer's update: with λ > 0
    the 1-step forecast head learns to announce 2; with λ = 0 it stays near uniform (CE ≈ ln 4)."""
    from forl_ma.agents.loss_conditioning import forecast_loss

    ces = {}
    for lam in (0.0, 2.0):
        venv = build_vec_env(run_config(method="rc", horizon=2, n_envs=2))
        extra = dict(batch_size=64, n_epochs=4) if algo_cls is FoRLPPO else {}
        model = algo_cls(
            "MlpPolicy", venv, horizon=2, lam=lam, seed=0, n_steps=64, ent_coef=0.0, learning_rate=3e-3, **extra
        )
        model._setup_learn(64)
        buf = model.rollout_buffer
        rng = np.random.default_rng(0)
        for _ in range(model.n_steps):
            obs = rng.normal(size=(2, venv.observation_space.shape[0])).astype(np.float32)
            actions = np.array([[2, rng.integers(4)], [2, rng.integers(4)]])
            with th.no_grad():
                _, log_prob, _, _ = model.policy.evaluate_with_distribution(th.as_tensor(obs), th.as_tensor(actions))
            buf.add(obs, actions, np.zeros(2), np.zeros(2), th.zeros(2), log_prob)
        buf.compute_returns_and_advantage(th.zeros(2), np.zeros(2))
        for _ in range(10 if algo_cls is FoRLPPO else 40):
            model.train()
        data = next(buf.get(None))
        _, _, _, dist = model.policy.evaluate_with_distribution(data.observations, data.actions)
        ces[lam] = forecast_loss(dist, data.forecast_targets, data.forecast_mask, model.layout, 1.0)[0].item()
        venv.close()
    assert ces[0.0] == pytest.approx(np.log(4), abs=0.05), ces
    assert ces[2.0] < 0.5, ces


@pytest.mark.parametrize("heads", ["all", "executed"])
def test_entropy_bonus_covers_the_chosen_heads(heads):
    """``entropy_heads="executed"``: the entropy in the loss is head 0's, and its gradient does
    not reach the forecast heads' output rows; ``"all"``: SB3's joint entropy over the L heads."""
    from forl_ma.agents.loss_conditioning import executed_entropy

    venv = build_vec_env(run_config(method="rc", horizon=3, n_envs=1))
    model = FoRLPPO("MlpPolicy", venv, horizon=3, seed=0, n_steps=16, batch_size=16, entropy_heads=heads)
    obs = th.as_tensor(np.random.default_rng(0).normal(size=(8, venv.observation_space.shape[0])), dtype=th.float32)
    data = type("Batch", (), {"observations": obs})()
    _, _, entropy, dist = model._evaluate(data, th.zeros((8, 3), dtype=th.long))
    head0 = executed_entropy(dist, model.layout)
    if heads == "executed":
        th.testing.assert_close(entropy, head0)
    else:
        assert th.all(entropy > head0 + 1e-3)
    entropy.mean().backward()
    grad = model.policy.action_net.weight.grad  # rows: head 0's 4 logits, then head 1's, head 2's
    assert grad[:4].abs().sum() > 0
    assert (grad[4:].abs().sum() == 0) == (heads == "executed")
    venv.close()
    with pytest.raises(ValueError, match="entropy_heads"):
        run_config(entropy_heads="forecast")


def test_a2c_variant_runs_on_the_same_code_path(tmp_path):
    cfg = run_config(
        method="rc+lc", algo="a2c", horizon=2, kappa=0.1, lam=0.5, timesteps=200, n_envs=2, algo_kwargs=dict(n_steps=20)
    )
    run = train(cfg, tmp_path / "a2c", print_every_s=None)
    _, model = load_run(run)
    assert isinstance(model, FoRLA2C)


def test_continuous_highway_forl_training_smoke(tmp_path):
    cfg = run_config(
        env="highway_v0",
        env_kwargs={"continuous": True, "config": {"duration": 4}},
        method="rc+lc",
        horizon=2,
        kappa=0.1,
        lam=0.5,
        timesteps=64,
        n_envs=2,
        algo_kwargs=dict(n_steps=32, batch_size=32, n_epochs=1),
    )
    run = train(cfg, tmp_path / "hw", print_every_s=None)
    config, model = load_run(run)
    res = evaluate_policy(model, config.env, episodes=1)
    assert set(res["ERR"]) == {2} and res["ERR"][2] >= 0.0


def test_interrupted_run_leaves_complete_files(tmp_path, monkeypatch):
    from stable_baselines3 import PPO

    def interrupt(self, *a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(PPO, "learn", interrupt)
    cfg = run_config(method="ppo", timesteps=1000, **TINY)
    with pytest.raises(KeyboardInterrupt):
        train(cfg, tmp_path / "i", print_every_s=None)
    status = json.loads((tmp_path / "i" / "run.json").read_text())
    assert status["status"] == "interrupted"
    assert (tmp_path / "i" / "model.zip").exists()
    assert not [p for p in (tmp_path / "i").iterdir() if p.name.startswith(".")]


def test_cli_train_then_evaluate(tmp_path, capsys):
    out = tmp_path / "cli"
    rc = cli_main(
        [
            "train",
            "--method",
            "rc",
            "-L",
            "3",
            "--kappa",
            "0.2",
            "--timesteps",
            "256",
            "--n-envs",
            "2",
            "--algo-kwargs",
            '{"n_steps": 128, "batch_size": 64, "n_epochs": 1}',
            "--out",
            str(out),
        ]
    )
    assert rc == 0
    rc = cli_main(["evaluate", str(out), "--episodes", "2"])
    assert rc == 0
    printed = capsys.readouterr().out
    assert "r_env" in printed and "IF(3)" in printed
    result = json.loads((out / "eval.json").read_text())
    assert result["episodes"] == 2 and set(result["IF"]) == {"2", "3"}
    assert cli_main(["train", "--env", "nope_v0", "--out", str(tmp_path / "x")]) == 2
    assert not (tmp_path / "x").exists()
    assert cli_main(["evaluate", str(tmp_path / "missing")]) == 2


def test_cli_finetune_continues_from_a_run(tmp_path):
    base = tmp_path / "base"
    assert (
        cli_main(
            [
                "train",
                "--method",
                "rc",
                "-L",
                "2",
                "--timesteps",
                "128",
                "--n-envs",
                "2",
                "--algo-kwargs",
                '{"n_steps": 64, "batch_size": 64, "n_epochs": 1}',
                "--out",
                str(base),
            ]
        )
        == 0
    )
    ft = tmp_path / "ft"
    assert cli_main(["finetune", str(base), "--timesteps", "128", "--out", str(ft)]) == 0
    cfg = json.loads((ft / "config.json").read_text())
    assert cfg["init_from"] == str(base) and cfg["timesteps"] == 128
    status = json.loads((ft / "run.json").read_text())
    assert status["timesteps"] >= 256  # continued counting from the base run


def test_evaluation_publishes_policy_probabilities_of_announced_actions(tmp_path):
    """The rollout loop sends each FoRL action as an Announcement: the published forecast
    carries the policy's probability of every announced element (the mode of 4 choices has
    p ≥ 1/4), equal to the policy's own per-head probabilities."""
    from forl_ma.envs import make_parallel_env
    from forl_ma.forl import FoRLWrapper
    from forl_ma.probes.policies import SB3Policy

    cfg = run_config(
        method="rc", horizon=3, timesteps=128, n_envs=1, algo_kwargs=dict(n_steps=128, batch_size=64, n_epochs=1)
    )
    run = train(cfg, tmp_path / "p", print_every_s=None)
    _, model = load_run(run)
    published = []

    class Recorder:
        def publish(self, message):
            published.append(message)

    env_fn = lambda: FoRLWrapper(make_parallel_env("lunarlander_v0"), horizon=3, channel=Recorder())
    evaluate_policy(model, env_fn, episodes=1)
    assert published and all(m.probabilities is not None and m.probabilities.shape == (3,) for m in published)
    assert all(np.all(m.probabilities >= 0.25 - 1e-6) for m in published)
    first = published[0]
    env = FoRLWrapper(make_parallel_env("lunarlander_v0"), horizon=3)
    obs, _ = env.reset(seed=0)
    out = SB3Policy(model).act(obs["agent_0"][None] if "agent_0" in obs else next(iter(obs.values()))[None])
    np.testing.assert_array_equal(out.actions[0], first.actions)
    np.testing.assert_allclose(out.probs[0][np.arange(3), out.actions[0]], first.probabilities, rtol=1e-6)
    env.close()


def test_evaluate_policy_runs_scripted_controllers_with_their_infos():
    from forl_ma.testing.toy_envs import ToyEnv

    seen = []

    class Always2:
        def reset(self):
            seen.append("reset")

        def act(self, obs, info):
            seen.append(info["sim_time"])
            return 2

    env = ToyEnv(length=3, agents=("d",))
    res = evaluate_policy(lambda e: {"d": Always2()}, lambda: env, episodes=2)
    assert res["r_env_mean"] == 3.0 and res["episode_length_mean"] == 3
    assert seen[:4] == ["reset", 0.0, 3.0, 6.0]  # controllers see the reset info, then each step's
    assert all(a["d"] == 2 for a in env.received)


def test_finetune_overrides_forl_weights_but_not_spaces(tmp_path):
    from forl_ma.runs.training import finetune

    base = train(
        run_config(method="rc+lc", horizon=2, kappa=0.05, lam=0.5, timesteps=128, **TINY),
        tmp_path / "b",
        print_every_s=None,
    )
    ft = finetune(base, tmp_path / "f", 128, overrides={"kappa": 0.2, "lam": 1.0}, print_every_s=None)
    cfg, model = load_run(ft)
    assert (cfg.forecast.kappa, cfg.loss.lam, model.lam) == (0.2, 1.0, 1.0)
    with pytest.raises(ValueError, match="horizon"):
        finetune(base, tmp_path / "g", 128, overrides={"horizon": 3})
    with pytest.raises(ConfigError, match="κ = 0"):  # an lc run keeps κ = 0
        finetune(
            train(run_config(method="lc", horizon=2, timesteps=128, **TINY), tmp_path / "lc", print_every_s=None),
            tmp_path / "h",
            128,
            overrides={"kappa": 0.2},
        )
    assert not (tmp_path / "g").exists()


def test_sigterm_during_training_closes_the_run_folder(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "term"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "forl_ma.cli",
            "train",
            "--method",
            "rc",
            "-L",
            "2",
            "--timesteps",
            "10000000",
            "--n-envs",
            "1",
            "--out",
            str(out),
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    deadline = time.time() + 120
    while not (out / "metrics.json").exists() and time.time() < deadline:  # training has started
        time.sleep(0.5)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=60) == 130
    status = json.loads((out / "run.json").read_text())
    assert status["status"] == "interrupted" and (out / "model.zip").exists()
    assert not [p for p in os.listdir(out) if p.startswith(".")]
