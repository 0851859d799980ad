"""Any env by name, import path or callable (EnvSpec / build_env / register_env), run configs
read back from disk, and the command line's one-line errors."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test

from forl_ma.cli import main as cli_main
from forl_ma.envs.registry import make_parallel_env, register_env
from forl_ma.envs.spec import EnvSpec, build_env
from forl_ma.forl import ForecastSpec, FoRLWrapper
from forl_ma.runs.config import ConfigError, RunConfig, load_config

TINY = ["--n-envs", "1", "--algo-kwargs", '{"n_steps": 64, "batch_size": 64, "n_epochs": 1}', "--net-arch", "32"]


def small_pursuit():
    """A module-level (picklable) factory: a small pursuit (two pursuers, two evaders)."""
    from pettingzoo.sisl import pursuit_v6

    return pursuit_v6.parallel_env(n_pursuers=2, n_evaders=2, x_size=8, y_size=8, max_cycles=40)


def aec_pursuit():
    """The same env as an AEC env (build_env converts it)."""
    from pettingzoo.sisl import pursuit_v6

    return pursuit_v6.env(n_pursuers=2, n_evaders=2, x_size=8, y_size=8, max_cycles=40)


def test_import_path_module_factory_and_callable_give_the_same_env():
    by_path = make_parallel_env("pettingzoo.sisl.pursuit_v6", n_pursuers=2, max_cycles=10)
    by_factory = make_parallel_env("tests.test_env_spec:small_pursuit")
    by_callable = make_parallel_env(small_pursuit)
    by_aec = make_parallel_env(aec_pursuit)
    try:
        assert by_path.possible_agents == ["pursuer_0", "pursuer_1"]
        assert by_factory.possible_agents == by_callable.possible_agents == by_aec.possible_agents
        parallel_api_test(by_aec, num_cycles=5)
    finally:
        for env in (by_path, by_factory, by_callable, by_aec):
            env.close()
    with pytest.raises(ValueError, match="unknown env 'nowhere_v0'"):
        EnvSpec("nowhere_v0")
    with pytest.raises(ValueError, match="cannot import module 'no_such_pkg.env_v0'"):
        EnvSpec("no_such_pkg.env_v0")
    with pytest.raises(ValueError, match="has no callable 'nope'"):
        EnvSpec("pettingzoo.sisl.pursuit_v6:nope")
    with pytest.raises(TypeError, match="pettingzoo.sisl.pursuit_v6.*nosuch"):
        make_parallel_env("pettingzoo.sisl.pursuit_v6", nosuch=1)


def test_aec_env_that_cannot_run_in_parallel_is_refused_by_name():
    from pettingzoo.classic import tictactoe_v3

    with pytest.raises(ValueError, match="tictactoe_v3.*is_parallelizable"):
        make_parallel_env("pettingzoo.classic.tictactoe_v3")
    assert not tictactoe_v3.env().metadata.get("is_parallelizable", False)


def test_build_env_wraps_chosen_agents_and_validates_the_spec():
    env = build_env(EnvSpec(small_pursuit, forecast=ForecastSpec(horizon=3, kappa=0.1), agents=["pursuer_1"]))
    try:
        assert isinstance(env, FoRLWrapper) and env.forl_agents == ("pursuer_1",)
        assert env.action_space("pursuer_0").n == 5 and env.action_space("pursuer_1").shape == (3,)
        env.reset(seed=0)
        _, _, _, _, infos = env.step({"pursuer_0": 1, "pursuer_1": np.array([1, 2, 3])})
        assert infos["pursuer_1"]["forecast"].tolist() == [1, 2, 3] and "forecast" not in infos["pursuer_0"]
    finally:
        env.close()
    with pytest.raises(ValueError, match="at least one agent"):
        EnvSpec(small_pursuit, forecast=ForecastSpec(), agents=[])
    with pytest.raises(ValueError, match="twice"):
        EnvSpec(small_pursuit, forecast=ForecastSpec(), agents=["pursuer_0", "pursuer_0"])
    with pytest.raises(ValueError, match="finite"):
        EnvSpec("lunarlander_v0", kwargs={"reward_scale": float("nan")})
    with pytest.raises(ValueError, match="short|built-in"):
        register_env("lunarlander_v0", small_pursuit)


def test_registered_callable_trains_and_rebuilds(tmp_path):
    from forl_ma.runs.training import load_run, train
    from tests.configs import run_config

    register_env("tiny_pursuit", small_pursuit)
    cfg = run_config(
        method="rc",
        env="tiny_pursuit",
        horizon=2,
        kappa=0.05,
        timesteps=128,
        n_envs=1,
        net_arch=(32,),
        algo_kwargs=dict(n_steps=64, batch_size=64, n_epochs=1),
    )
    run = train(cfg, tmp_path / "reg", print_every_s=None)
    config, model = load_run(run)
    assert config.env.env == "tiny_pursuit" and config == cfg.resolved()
    env = build_env(config.env)
    try:
        assert env.observation_space("pursuer_0").shape == model.observation_space.shape
    finally:
        env.close()


def test_cli_trains_pursuit_by_import_path_and_a_fresh_process_evaluates_it(tmp_path):
    out = tmp_path / "pursuit"
    assert (
        cli_main(
            [
                "train",
                "--env",
                "pettingzoo.sisl.pursuit_v6",
                "--env-kwargs",
                '{"max_cycles": 50}',
                "--method",
                "rc",
                "-L",
                "2",
                "--kappa",
                "0.05",
                "--timesteps",
                "256",
                *TINY,
                "--out",
                str(out),
            ]
        )
        == 0
    )
    saved = json.loads((out / "config.json").read_text())
    assert saved["env"]["env"] == "pettingzoo.sisl.pursuit_v6" and saved["env"]["forecast"]["horizon"] == 2
    proc = subprocess.run(
        [sys.executable, "-m", "forl_ma.cli", "evaluate", str(out), "--episodes", "1"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    result = json.loads((out / "eval.json").read_text())
    assert result["episode_length_mean"] == 50 and set(result["IF"]) == {"2"}


def test_config_files_are_validated_naming_the_file(tmp_path):
    path = tmp_path / "config.json"
    good = RunConfig().to_dict()
    for text, message in (
        ("", "empty"),
        ("{", "not valid JSON"),
        ("[]", "JSON object"),
        (json.dumps({**good, "nosuch": 1}), "unknown keys \\['nosuch'\\]"),
        (json.dumps({**good, "timesteps": "10"}), "timesteps must be an integer"),
        (json.dumps({**good, "algo": {**good["algo"], "kwargs": {"n_stepz": 8}}}), "n_stepz"),
        (json.dumps({**good, "method": "lc"}), "κ = 0"),
    ):
        path.write_text(text)
        with pytest.raises(ConfigError, match=message) as err:
            load_config(path)
        assert str(path) in str(err.value)
    path.write_text(json.dumps(good))
    assert load_config(path) == RunConfig()


def test_shipped_checkpoint_configs_are_in_the_current_form():
    from forl_ma.experiments.demo import CHECKPOINTS

    for name in ("ppo", "forl5", "forl5_glosa_ft"):
        data = json.loads((CHECKPOINTS / name / "config.json").read_text())
        assert data["version"] == 2
        config = load_config(CHECKPOINTS / name / "config.json")
        assert config.to_dict() == data
    ft = load_config(CHECKPOINTS / "forl5_glosa_ft" / "config.json")
    assert ft.env.glosa["penetration"] == 1.0 and "glosa" not in ft.env.kwargs


def test_old_flat_config_with_glosa_in_env_kwargs_is_converted():
    old = {
        "env": "intersection_v0",
        "env_kwargs": {"episode_seconds": 60, "glosa": {"penetration": 0.5}},
        "method": "lc",
        "horizon": 3,
        "kappa": 0.0,
        "lam": 0.5,
        "seed": 2,
    }
    config = RunConfig.from_dict(old)
    assert config.env.glosa == {"penetration": 0.5} and config.env.kwargs == {"episode_seconds": 60}
    assert (config.method, config.forecast.horizon, config.loss.lam, config.algo.seed) == ("lc", 3, 0.5, 2)


@pytest.mark.parametrize(
    "argv, message",
    [
        (["train", "--method", "lc", "--kappa", "0.1"], "'lc' trains with κ = 0"),
        (["train", "--method", "ppo", "-L", "3"], "ppo"),
        (["train", "--seed", "-1"], "seed must be an integer ≥ 0"),
        (["train", "--env-kwargs", '{"reward_scale": NaN}'], "env_kwargs.reward_scale must be finite"),
        (["train", "--algo-kwargs", '{"n_steps": 0}'], "n_steps must be an integer ≥ 1"),
        (["train", "--env", "nowhere_v0"], "unknown env"),
    ],
)
def test_cli_config_errors_are_one_line_and_create_nothing(tmp_path, capsys, argv, message):
    out = tmp_path / "run"
    assert cli_main([*argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"forl-ma {argv[0]}: error: ") and message in err and "\n" not in err
    assert not out.exists()


def test_cli_runtime_errors_are_one_line(tmp_path, capsys):
    run = tmp_path / "run"
    assert cli_main(["train", "--method", "rc", "-L", "2", "--timesteps", "64", *TINY, "--out", str(run)]) == 0
    capsys.readouterr()
    assert cli_main(["evaluate", str(run), "--episodes", "1", "--seed", "-1"]) == 2  # gymnasium's check
    assert "error:" in capsys.readouterr().err
    assert cli_main(["evaluate", str(run), "--json", str(tmp_path)]) == 2
    assert "is a folder" in capsys.readouterr().err
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "model.zip").write_bytes(b"")
    (tmp_path / "bad" / "config.json").write_text("")
    assert cli_main(["evaluate", str(tmp_path / "bad")]) == 2
    assert f"{tmp_path / 'bad' / 'config.json'}: the file is empty" in capsys.readouterr().err
    assert cli_main(["finetune", str(run), "--kappa", "nan", "--timesteps", "64", "--out", str(tmp_path / "f")]) == 2
    assert "kappa must be finite" in capsys.readouterr().err
    with pytest.raises(ValueError):
        cli_main(["--debug", "evaluate", str(tmp_path / "bad")])
