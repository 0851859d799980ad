"""Sweeps: expansion and stable ids, a real kill of a running sweep and its resume without
repeating finished trials, the summary over seeds."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from forl_ma.cli import main as cli_main
from forl_ma.runs.run_folder import latest_checkpoint
from forl_ma.sweeps.results import summarise
from forl_ma.sweeps.spec import SweepError, SweepSpec, expand, load_sweep_spec
from forl_ma.sweeps.trial import trial_command, trial_dir

BASE = {
    "env": "lunarlander_v0",
    "method": "rc",
    "horizon": 2,
    "timesteps": 512,
    "n_envs": 1,
    "net_arch": [32, 32],
    "algo_kwargs": {"n_steps": 128, "batch_size": 64, "n_epochs": 1},
}


def test_grid_expansion_ids_and_what_each_method_takes():
    spec = SweepSpec.from_dict(
        {"base": BASE, "grid": {"method": ["ppo", "rc", "lc"], "kappa": [0.05, 0.1], "seed": [0, 1]}}
    )
    trials = expand(spec)
    # ppo takes no κ and lc trains with κ = 0: their κ axis collapses (2 + 4 + 2 trials, not 12)
    assert len(trials) == 8 and len({t.id for t in trials}) == 8
    by = {(t.config.method, t.params.get("kappa"), t.config.algo.seed): t for t in trials}
    assert by[("rc", 0.1, 1)].config.forecast.kappa == 0.1
    assert by[("lc", None, 0)].config.forecast.kappa == 0.0 and by[("ppo", None, 0)].config.forecast is None
    # the id is the trial's content: the same in a reordered spec, new when a value changes
    reordered = SweepSpec.from_dict(
        {"base": BASE, "grid": {"seed": [1, 0], "kappa": [0.1, 0.05], "method": ["lc", "rc", "ppo"]}}
    )
    assert {t.id for t in expand(reordered)} == {t.id for t in trials}
    other = SweepSpec.from_dict({"base": {**BASE, "timesteps": 1024}, "grid": {"seed": [0]}})
    assert expand(other)[0].id not in {t.id for t in trials}
    # dotted keys reach any config field; L is the horizon
    dotted = expand(SweepSpec.from_dict({"base": BASE, "grid": {"algo.kwargs.learning_rate": [1e-4], "L": [3]}}))
    assert dotted[0].config.algo.kwargs["learning_rate"] == 1e-4 and dotted[0].config.forecast.horizon == 3


def test_random_search_is_reproducible_and_bad_specs_are_named(tmp_path):
    data = {
        "base": BASE,
        "search": "random",
        "samples": 5,
        "random_seed": 3,
        "random": {"kappa": {"log_uniform": [0.01, 0.2]}, "seed": {"choice": [0, 1]}},
    }
    a, b = expand(SweepSpec.from_dict(data)), expand(SweepSpec.from_dict(data))
    assert [t.id for t in a] == [t.id for t in b]
    assert all(0.01 <= t.config.forecast.kappa <= 0.2 for t in a)
    with pytest.raises(SweepError, match="kapa"):
        SweepSpec.from_dict({"base": BASE, "grid": {"kapa": [0.1]}})
    with pytest.raises(SweepError, match="grid.kappa"):
        SweepSpec.from_dict({"base": BASE, "grid": {"kappa": 0.1}})
    with pytest.raises(SweepError, match="lam"):  # a combination the run config rejects names its values
        expand(SweepSpec.from_dict({"base": {**BASE, "method": "rc+lc"}, "grid": {"lam": [-1.0]}}))
    bad = tmp_path / "bad.toml"
    bad.write_text("[grid\nkappa = [1]")
    with pytest.raises(SweepError, match="not valid TOML"):
        load_sweep_spec(bad)


def test_summary_is_mean_and_std_over_seeds():
    rows = [
        {"kappa": 0.1, "seed": 0, "r_env_mean": 10.0, "IF_5": 0.2},
        {"kappa": 0.1, "seed": 1, "r_env_mean": 20.0, "IF_5": 0.4},
        {"kappa": 0.2, "seed": 0, "r_env_mean": 5.0, "IF_5": 0.9},
    ]
    s = summarise(rows, ["kappa", "seed"])
    assert s[0] == pytest.approx(
        {"kappa": 0.1, "n": 2, "r_env": 15.0, "r_env_std_seeds": 5.0, "IF_5": 0.3, "IF_5_std": 0.1}
    )
    assert s[1]["n"] == 1 and s[1]["r_env"] == 5.0


def _mtimes(out: Path, ids) -> dict:
    return {i: (trial_dir(out, i) / "result.json").stat().st_mtime_ns for i in ids}


@pytest.mark.slow
def test_killed_sweep_resumes_without_repeating_finished_trials(tmp_path):
    spec = tmp_path / "toy.toml"
    spec.write_text(
        "checkpoint_every = 128\n[base]\n"
        + "".join(f"{k} = {json.dumps(v) if not isinstance(v, dict) else _toml_table(v)}\n" for k, v in BASE.items())
        + "[grid]\nkappa = [0.05, 0.1]\nseed = [0, 1]\n[evaluation]\nepisodes = 1\n"
    )
    out = tmp_path / "sweep"
    trials = expand(load_sweep_spec(spec))
    proc = subprocess.Popen(
        [sys.executable, "-m", "forl_ma.cli", "sweep", str(spec), "--out", str(out), "--jobs", "2"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,  # its own process group: the kill below takes the trials too
    )
    deadline = time.time() + 400
    finished, mid = [], []
    while time.time() < deadline and proc.poll() is None:
        finished = [t.id for t in trials if (trial_dir(out, t.id) / "result.json").exists()]
        mid = [
            t.id
            for t in trials
            if t.id not in finished
            and (trial_dir(out, t.id) / "run").is_dir()
            and latest_checkpoint(trial_dir(out, t.id) / "run") is not None
        ]
        if finished and mid:
            break
        time.sleep(0.05)
    assert proc.poll() is None and finished and mid, "the sweep ended before it could be killed"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    finished = [t.id for t in trials if (trial_dir(out, t.id) / "result.json").exists()]
    before = _mtimes(out, finished)
    killed = [i for i in mid if i not in finished]
    # a trial may be killed after its training finished but before its evaluation wrote
    # result.json: then it is only evaluated again, not retrained
    trained = {
        i: json.loads((trial_dir(out, i) / "run" / "run.json").read_text())["status"] in ("completed", "finished")
        for i in killed
    }
    assert cli_main(["sweep", str(spec), "--out", str(out), "--jobs", "2"]) == 0
    assert _mtimes(out, finished) == before  # finished trials were not run again
    for tid in killed:
        starts = json.loads((trial_dir(out, tid) / "run" / "run.json").read_text())["starts"]
        if trained[tid]:
            assert len(starts) == 1  # not trained again
        else:  # killed mid-training: continued from its checkpoint
            assert len(starts) == 2 and starts[1]["from_step"] >= 128
    for t in trials:  # run.json names the command that reruns the trial, not the sweep's argv
        record = json.loads((trial_dir(out, t.id) / "run" / "run.json").read_text())
        assert record["command"] == trial_command(trial_dir(out, t.id))
        assert record["command"][-2:] == ["forl_ma.sweeps.trial", str(trial_dir(out, t.id).resolve())]
    rows = json.loads((out / "results.json").read_text())
    assert sorted(r["id"] for r in rows) == sorted(t.id for t in trials)
    assert all(r["timesteps"] == 512 for r in rows)
    summary = json.loads((out / "summary.json").read_text())
    assert [(s["kappa"], s["n"]) for s in summary] == [(0.05, 2), (0.1, 2)]
    mean = sum(r["r_env_mean"] for r in rows if r["kappa"] == 0.05) / 2
    assert summary[0]["r_env"] == pytest.approx(mean)
    assert (out / "frontier_kappa.png").stat().st_size > 0


def _toml_table(d: dict) -> str:
    return "{" + ", ".join(f"{k} = {json.dumps(v)}" for k, v in d.items()) + "}"
