"""The probe pipeline end to end on real SB3 models (tiny PPO and FoRL RC runs on
lunarlander_v0), through the ``forl-ma probe`` entry point, with the paper's Transformer."""

import json
import math

import numpy as np
import pytest
import torch

torch.set_num_threads(1)

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    from forl_ma.runs.training import train
    from tests.configs import run_config

    root = tmp_path_factory.mktemp("runs")
    small = dict(n_steps=128, batch_size=64, n_epochs=1)
    out = {}
    for name, method in (("ppo", "ppo"), ("forl", "rc")):
        forl = dict(horizon=3, kappa=0.1) if method != "ppo" else {}
        cfg = run_config(
            env="lunarlander_v0", method=method, timesteps=256, seed=0, n_envs=2, algo_kwargs=small, **forl
        )
        out[name] = train(cfg, root / name, progress_bar=False, print_every_s=None)
    return out


def _probe(args_list):
    from forl_ma.cli import main

    return main(["probe", *args_list])


def test_probe_cli_end_to_end_on_ppo_and_forl_runs(runs, tmp_path, capsys):
    out = tmp_path / "probe"
    rc = _probe(
        [
            str(runs["ppo"]),
            str(runs["forl"]),
            "--horizons",
            "2",
            "3",
            "--train",
            "1500",
            "--val",
            "300",
            "--test",
            "400",
            "--epochs",
            "1",
            "--q-samples",
            "200",
            "--out",
            str(out),
            "--no-progress",
            "--dataset-dir",
            str(tmp_path / "data"),
            "--state-visitation",
        ]
    )
    assert rc == 0
    text = capsys.readouterr().out
    assert "SAP_IS" in text and "state visitation" in text
    rep = json.loads((out / "probe_report.json").read_text())
    assert (out / "probe_report.csv").read_text().startswith("label,agent,metric,h,IF,SAP,SAP_IS,WMU,Q,C")
    ppo, forl = rep["rows"]
    for row in (ppo, forl):
        assert row["agent"] == "agent_0" and row["metric"] == "acc_seq"
        assert row["sizes"] == {"train": 1500, "val": 300, "test": 400}
        for probe in ("SAP", "SAP_IS", "WMU"):
            for h in ("2", "3"):
                assert 0.0 <= row[probe][h] <= 1.0, (row["label"], probe, h)
        assert row["SAP"]["3"] <= row["SAP"]["2"] + 1e-9  # a longer sequence is never easier
        assert row["Q"] > 0 and math.isfinite(row["Q"])
        assert 0 < row["C"] < 8
    assert ppo["IF"] == {"2": None, "3": None} and "not a FoRL agent" in ppo["skipped"]["IF"]
    assert 0.0 <= forl["IF"]["3"] <= forl["IF"]["2"] <= 1.0
    assert forl["forl"]["horizon"] == 3
    vl = forl["variable_length"]
    assert vl["retention"]["0.0"]["3"] == 1.0 and 0 <= vl["retention"]["0.9"]["3"] <= 1
    sv = rep["state_visitation"]["per_agent"]["agent_0"]
    assert sv["variant"] == "SAP_IS" and sv["n_matched"] == 400
    # recorded datasets were saved, one folder per target named label-<content hash>
    (ppo_data,) = (tmp_path / "data").glob("ppo-*")
    assert (ppo_data / "manifest.json").exists()
    from forl_ma.probes.dataset import load_dataset

    (forl_data,) = (tmp_path / "data").glob("forl-*")
    ds = load_dataset(forl_data)
    te = ds.get("test", "agent_0")
    assert te.hidden.shape == (400, 256)  # last hidden layer of the 256-256 MLP
    assert te.forecasts.shape == (400, 3) and te.policy_obs.shape == (400, 8 + 2 * 4)
    assert np.allclose(te.probs.sum(1), 1, atol=1e-5)


def test_probe_cli_bad_inputs(tmp_path, capsys):
    assert _probe([str(tmp_path / "nope"), "--no-progress"]) == 2
    assert "neither a run folder" in capsys.readouterr().err
    assert _probe(["controller:fixed_time", "--no-progress"]) == 2
    assert "needs --env" in capsys.readouterr().err
    assert _probe(["controller:nonsense", "--env", "intersection_v0", "--no-progress"]) == 2
    assert "unknown controller" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        _probe(["x", "--train", "0"])


def test_sb3_policy_outputs_match_predict(runs):
    from forl_ma.envs.spec import build_env
    from forl_ma.probes.policies import SB3Policy
    from forl_ma.runs.training import load_run

    for name in ("ppo", "forl"):
        config, model = load_run(runs[name])
        env = build_env(config.env)
        obs, _ = env.reset(seed=0)
        batch = np.stack([obs["agent_0"]] * 3)
        out = SB3Policy(model).act(batch)
        ref, _ = model.predict(batch, deterministic=True)
        assert np.array_equal(out.actions, ref)
        assert out.hidden.shape == (3, 256)
        assert out.probs.shape == ((3, 4) if name == "ppo" else (3, 3, 4))
