"""The Ray Tune engine on a local 2-CPU Ray: a 2-trial sweep, and a trial Tune stops."""

from __future__ import annotations

import json

import pytest

from forl_ma.runs.run_folder import status
from forl_ma.runs.training import load_run
from forl_ma.sweeps.runner import run_sweep
from forl_ma.sweeps.spec import SweepSpec, expand
from forl_ma.sweeps.trial import prepare_trial, trial_command, trial_dir
from tests.test_sweep import BASE

ray = pytest.importorskip("ray", reason='the Ray engine needs the ray extra: pip install -e ".[ray]"')


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, runtime_env={"env_vars": {"OMP_NUM_THREADS": "1"}})
    yield
    ray.shutdown()


@pytest.mark.slow
def test_tune_runs_the_sweep_and_a_tune_stop_leaves_a_stopped_run(tmp_path, local_ray):
    from forl_ma.integrations.tune import run_tune

    spec = SweepSpec.from_dict(
        {"base": BASE, "grid": {"seed": [0, 1]}, "evaluation": {"episodes": 1}, "checkpoint_every": 128}
    )
    out = run_sweep(spec, tmp_path / "sweep", ray="local", jobs=2)
    assert sorted(out["finished"]) == sorted(out["trials"]) and not out["failed"]
    rows = json.loads((tmp_path / "sweep" / "results.json").read_text())
    assert len(rows) == 2 and all(r["timesteps"] == 512 for r in rows)
    for tid in out["trials"]:
        run = trial_dir(tmp_path / "sweep", tid) / "run"
        assert status(run) == "finished"
        assert len(json.loads((run / "metrics.json").read_text())) == 4  # one row per rollout
        # the command that reruns the trial, not the Ray worker's command line
        command = json.loads((run / "run.json").read_text())["command"]
        assert command == trial_command(trial_dir(tmp_path / "sweep", tid))
    # run again: nothing is repeated
    again = run_sweep(spec, tmp_path / "sweep", ray="local", jobs=2)
    assert sorted(again["skipped"]) == sorted(out["trials"]) and not again["finished"]

    # a trial Tune stops after 2 results (rollouts) is saved, "stopped" and loadable
    long = SweepSpec.from_dict({"base": {**BASE, "timesteps": 100_000}, "grid": {"seed": [0]}})
    (trial,) = expand(long)
    prepare_trial(tmp_path / "long", trial, 128)
    stopped = run_tune(tmp_path / "long", [trial], stop={"training_iteration": 2})
    assert not stopped.finished and not stopped.failed
    run = trial_dir(tmp_path / "long", trial.id) / "run"
    assert status(run) == "stopped"
    _, model = load_run(run)
    assert 256 <= model.num_timesteps < 100_000
