"""Reliability: loading runs no code, run folders survive kills, races, full disks and reuse.

The crafted checkpoint is an SB3-style ``model.zip`` whose ``data`` member carries a pickle that
creates a marker file when unpickled; every load path must refuse it (clear error) and the
marker must never appear.
"""

from __future__ import annotations

import base64
import json
import os
import pickle
import shutil
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest
import torch as th

from forl_ma.cli import main as cli_main
from forl_ma.runs import run_folder
from forl_ma.runs.checkpoint import UntrustedPickleError, load_sb3_zip
from forl_ma.runs.config import RunConfig
from forl_ma.runs.run_folder import CheckpointWriteError, RunFolder, RunLockedError, latest_checkpoint, status
from forl_ma.runs.training import load_run, resume, train
from tests.configs import run_config

TINY = dict(n_envs=1, net_arch=[32, 32], algo_kwargs=dict(n_steps=256, batch_size=64, n_epochs=1))
CLI_TINY = ["--n-envs", "1", "--algo-kwargs", '{"n_steps": 256, "batch_size": 64, "n_epochs": 1}']


# ----------------------------------------------------------------------------- crafted pickle


class _WritesMarker:
    def __init__(self, path: str):
        self.path = path

    def __reduce__(self):
        return (open, (self.path, "w"))


def _evil_zip(path: Path, marker: Path) -> Path:
    payload = base64.b64encode(pickle.dumps(_WritesMarker(str(marker)))).decode()
    data = {"observation_space": {":type:": "<class 'gymnasium.spaces.box.Box'>", ":serialized:": payload}}
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("data", json.dumps(data))
        zf.writestr("_stable_baselines3_version", "2.3.0")
    return path


def _evil_run(folder: Path, marker: Path, **config) -> Path:
    folder.mkdir(parents=True)
    cfg = run_config(env="lunarlander_v0", method="ppo", timesteps=256, **{**TINY, **config})
    (folder / "config.json").write_text(json.dumps(cfg.to_dict()))
    (folder / "run.json").write_text(json.dumps({"status": "completed", "command": ["forl-ma", "train"]}))
    _evil_zip(folder / "model.zip", marker)
    return folder


def test_the_crafted_zip_does_run_code_when_trusted(tmp_path):
    """The payload is real: SB3's own loader (trust_pickle=True) creates the marker."""
    from stable_baselines3 import PPO

    marker = tmp_path / "marker"
    with pytest.raises(Exception):  # noqa: B017 (whatever SB3 raises after the payload ran)
        load_sb3_zip(_evil_zip(tmp_path / "m.zip", marker), PPO, trust_pickle=True)
    assert marker.exists()


def test_no_load_path_unpickles_a_crafted_checkpoint(tmp_path, capsys):
    marker = tmp_path / "marker"
    run = _evil_run(tmp_path / "run", marker)
    demo_src = tmp_path / "ckpts"
    for name in ("ppo", "forl5", "forl5_glosa_ft"):
        _evil_run(demo_src / name, marker)
    with pytest.raises(UntrustedPickleError, match="trust"):
        load_run(run)
    commands = {
        "evaluate": ["evaluate", str(run), "--episodes", "1"],
        "probe run": ["probe", str(run), "--train", "50", "--val", "20", "--test", "20", "--out", str(tmp_path / "p1")],
        "probe zip": [
            "probe",
            str(run / "model.zip"),
            "--env",
            "lunarlander_v0",
            "--train",
            "50",
            "--val",
            "20",
            "--test",
            "20",
            "--out",
            str(tmp_path / "p2"),
        ],
        "finetune": ["finetune", str(run), "--timesteps", "256", "--out", str(tmp_path / "ft")],
        "demo": ["demo", "--checkpoints", str(demo_src), "--episodes", "1", "--out", str(tmp_path / "demo")],
    }
    for name, argv in commands.items():
        capsys.readouterr()
        assert cli_main(argv) == 2, name
        err = capsys.readouterr().err
        assert "unpickling" in err and "--trust-pickle" in err and "Traceback" not in err, (name, err)
        assert not marker.exists(), name
    assert not (tmp_path / "ft").exists()


def test_a_run_folder_with_a_checkpoint_never_reads_its_zip(tmp_path):
    run = train(run_config(method="ppo", timesteps=256, **TINY), tmp_path / "run", print_every_s=None)
    marker = tmp_path / "marker"
    _evil_zip(run / "model.zip", marker)  # someone swapped SB3's copy
    config, model = load_run(run)
    assert model.num_timesteps == 256 and not marker.exists()


def test_config_json_cannot_make_sumo_write_files(tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    run = _evil_run(tmp_path / "run", tmp_path / "marker")
    cfg = json.loads((run / "config.json").read_text())
    for bad in (["--tripinfo-output", str(victim)], [f"--fcd-output={victim}"], ["-a", "x.add.xml"], ["--log", "x"]):
        cfg["env"]["kwargs"] = {"sumo_args": bad}
        (run / "config.json").write_text(json.dumps(cfg))
        with pytest.raises(ValueError, match="write or read extra files"):
            load_run(run)
        assert cli_main(["evaluate", str(run), "--episodes", "1"]) == 2
    assert victim.read_text() == "precious"
    cfg["env"]["kwargs"] = {"sumo_args": ["--time-to-teleport", "100"]}  # harmless options stay allowed
    assert run_folder.unsafe_env_options(cfg["env"]["kwargs"]) == []
    (run / "config.json").write_text("{}")
    with pytest.raises(ValueError, match="non-empty JSON object"):
        load_run(run)
    (run / "config.json").write_text('{"env": "lunarlander_v0", "kappa": NaN}')
    with pytest.raises(ValueError, match="kappa"):
        load_run(run)


# --------------------------------------------------------------------------- kill and resume


def _rows(run: Path) -> list[dict]:
    return json.loads((run / "metrics.json").read_text())


def _learning(rows: list[dict]) -> list[dict]:
    """The rows without their wall-clock columns."""
    return [{k: v for k, v in r.items() if k not in ("wall_s", "steps_per_s")} for r in rows]


def test_sigkill_mid_training_then_resume(tmp_path):
    out = tmp_path / "killed"
    argv = [
        "train",
        "--method",
        "ppo",
        "--timesteps",
        "3072",
        "--checkpoint-every",
        "512",
        "--seed",
        "3",
        *CLI_TINY,
        "--out",
        str(out),
    ]
    proc = subprocess.Popen(
        [sys.executable, "-m", "forl_ma.cli", *argv], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None:
        ckpt = latest_checkpoint(out) if out.exists() else None
        if ckpt is not None and int(ckpt.name) >= 1024:
            break
        time.sleep(0.05)
    assert proc.poll() is None, "training ended before it could be killed"
    assert status(out) == "running"
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    assert status(out) == "dead"
    step = int(latest_checkpoint(out).name)
    assert cli_main(["train", "--resume", str(out)]) == 0
    assert status(out) == "finished"
    record = json.loads((out / "run.json").read_text())
    assert record["timesteps"] == 3072 and record["starts"][-1]["from_step"] == step
    rows = _rows(out)
    assert [r["timesteps"] for r in rows] == list(range(256, 3072 + 1, 256))  # contiguous, no repeats
    assert not [p for p in out.rglob("*") if p.name.endswith(".tmp")]
    # the same run uninterrupted: same steps and config; identical learning up to the checkpoint
    ref = train(
        run_config(method="ppo", timesteps=3072, seed=3, **{**TINY, "net_arch": [256, 256]}),
        tmp_path / "ref",
        print_every_s=None,
        checkpoint_every=512,
    )
    assert json.loads((ref / "config.json").read_text()) == json.loads((out / "config.json").read_text())
    assert json.loads((ref / "run.json").read_text())["timesteps"] == 3072
    n = step // 256
    assert _learning(_rows(ref))[:n] == _learning(rows)[:n]


def test_resume_from_a_checkpoint_is_deterministic_and_keeps_its_state(tmp_path, monkeypatch):
    """An interrupt at step 768 leaves a checkpoint; two resumes of it give bit-identical models
    and metrics; the checkpoint's weights are the uninterrupted run's weights at that step."""
    cfg = run_config(method="rc+lc", horizon=2, timesteps=1536, seed=1, **TINY)
    original = run_folder.CheckpointCallback._on_rollout_start
    weights_at = {}

    def stop_at_768(self):
        original(self)
        if self.model.num_timesteps == 768:
            weights_at[self.folder.path.name] = {k: v.clone() for k, v in self.model.policy.state_dict().items()}
            if self.folder.path.name == "a":
                raise KeyboardInterrupt

    monkeypatch.setattr(run_folder.CheckpointCallback, "_on_rollout_start", stop_at_768)
    with pytest.raises(KeyboardInterrupt):
        train(cfg, tmp_path / "a", print_every_s=None, checkpoint_every=512)
    train(cfg, tmp_path / "full", print_every_s=None, checkpoint_every=512)
    monkeypatch.setattr(run_folder.CheckpointCallback, "_on_rollout_start", original)
    assert status(tmp_path / "a") == "interrupted" and latest_checkpoint(tmp_path / "a").name == f"{768:012d}"
    _, at_ckpt = load_run(tmp_path / "a")
    for k, v in at_ckpt.policy.state_dict().items():
        assert th.equal(v, weights_at["full"][k]), k
    shutil.copytree(tmp_path / "a", tmp_path / "b")
    resume(tmp_path / "a", print_every_s=None)
    resume(tmp_path / "b", print_every_s=None)
    (_, ma), (_, mb) = load_run(tmp_path / "a"), load_run(tmp_path / "b")
    for k, v in ma.policy.state_dict().items():
        assert th.equal(v, mb.policy.state_dict()[k]), k
    assert _learning(_rows(tmp_path / "a")) == _learning(_rows(tmp_path / "b"))
    assert _learning(_rows(tmp_path / "a"))[:3] == _learning(_rows(tmp_path / "full"))[:3]
    assert ma.num_timesteps == 1536 == load_run(tmp_path / "full")[1].num_timesteps


# ---------------------------------------------------------------------------------- races


def test_two_writers_into_one_folder(tmp_path):
    out = tmp_path / "shared"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "forl_ma.cli",
            "train",
            "--method",
            "ppo",
            "--timesteps",
            "10000000",
            *CLI_TINY,
            "--out",
            str(out),
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.time() + 120
        while time.time() < deadline and not (out / "metrics.json").exists():
            time.sleep(0.1)
        assert status(out) == "running"
        cfg = RunConfig.from_dict(json.loads((out / "config.json").read_text()))
        t0 = time.monotonic()
        with pytest.raises(RunLockedError, match="running training|another training"):
            train(cfg, out, print_every_s=None)
        with pytest.raises(RunLockedError):
            train(cfg, out, print_every_s=None, overwrite=True)
        with pytest.raises(RunLockedError):
            resume(out)
        assert time.monotonic() - t0 < 30  # failed at once, did not wait for the lock
        assert json.loads((out / "run.json").read_text())["pid"] == proc.pid
    finally:
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=60) == 130
    assert status(out) == "interrupted"


def test_second_writer_in_process_fails_at_once(tmp_path):
    config = run_config(method="ppo", **TINY).to_dict()
    with RunFolder.open(tmp_path / "r", config):
        with pytest.raises(RunLockedError, match="another training"):
            RunFolder.open(tmp_path / "r", config)


# ------------------------------------------------------------------------------- full disk


@pytest.fixture
def small_disk(tmp_path):
    mount = tmp_path / "disk"
    mount.mkdir()
    if os.geteuid() != 0:
        pytest.skip("a full disk is simulated with a tmpfs mount, which needs root")
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=8m", "tmpfs", str(mount)], capture_output=True).returncode:
        pytest.skip("mount -t tmpfs is not permitted here (container without CAP_SYS_ADMIN)")
    yield mount
    subprocess.run(["umount", str(mount)], check=False)


def _fill(folder: Path) -> Path:
    """Use up every free byte of the file system ``folder`` is on."""
    filler = folder / "filler"
    fd = os.open(filler, os.O_WRONLY | os.O_CREAT | os.O_TRUNC)
    try:
        for chunk in (1 << 16, 1):
            try:
                while True:
                    os.write(fd, b"\0" * chunk)
            except OSError:
                pass
    finally:
        os.close(fd)
    return filler


@pytest.mark.parametrize("fill_before_save", [1, 2])
def test_disk_full_while_saving_keeps_the_last_good_checkpoint(small_disk, monkeypatch, fill_before_save):
    """1: the disk fills before the first save (the final one: no checkpoint, clear error);
    2: before the second (a periodic one fails: the first stays loadable)."""
    out = small_disk / "run"
    calls = []
    original = RunFolder.save

    def save(self, snapshot, final=False):
        calls.append(snapshot.num_timesteps)
        if len(calls) == fill_before_save:
            _fill(small_disk)
        return original(self, snapshot, final)

    monkeypatch.setattr(RunFolder, "save", save)
    cfg = run_config(method="ppo", timesteps=1536, **TINY)
    every = 10**6 if fill_before_save == 1 else 512
    with pytest.raises(CheckpointWriteError, match="No space left on device") as err:
        train(cfg, out, print_every_s=None, checkpoint_every=every)
    assert ("no checkpoint is kept" if fill_before_save == 1 else "last good checkpoint (step 512) is kept") in str(
        err.value
    )
    assert not [p for p in out.rglob("*") if p.name.endswith(".tmp")]
    monkeypatch.setattr(RunFolder, "save", original)
    (small_disk / "filler").unlink()
    if fill_before_save == 2:
        assert load_run(out)[1].num_timesteps == 512
    assert status(out) in ("failed", "dead")
    resume(out, print_every_s=None)  # room again: the run continues to its target
    assert status(out) == "finished" and load_run(out)[1].num_timesteps == 1536


# ------------------------------------------------------------------------ signals and --out


def test_signal_during_set_up_and_second_ctrl_c_during_final_save(tmp_path, monkeypatch):
    from forl_ma.runs import training

    def sigterm_while_building(config):
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(5)
        raise AssertionError("SIGTERM did not interrupt the set-up")

    monkeypatch.setattr(training, "build_vec_env", sigterm_while_building)
    with pytest.raises(KeyboardInterrupt):
        train(run_config(method="ppo", timesteps=256, **TINY), tmp_path / "setup", print_every_s=None)
    assert status(tmp_path / "setup") == "interrupted"
    assert not [p for p in (tmp_path / "setup").iterdir() if p.name.endswith(".tmp")]
    monkeypatch.undo()

    original = training.save_model_atomic

    def ctrl_c_midway(model, path):
        os.kill(os.getpid(), signal.SIGINT)  # a second Ctrl-C while the final save runs
        return original(model, path)

    monkeypatch.setattr(training, "save_model_atomic", ctrl_c_midway)
    run = train(run_config(method="ppo", timesteps=256, **TINY), tmp_path / "save", print_every_s=None)
    assert status(run) == "finished" and (run / "model.zip").stat().st_size > 0
    assert load_run(run)[1].num_timesteps == 256
    assert not [p for p in run.rglob("*") if p.name.endswith(".tmp")]


def test_out_folder_rules(tmp_path):
    cfg = run_config(method="ppo", timesteps=256, **TINY)
    user = tmp_path / "mine"
    user.mkdir()
    (user / "notes.txt").write_text("keep me")
    with pytest.raises(FileExistsError, match="not a run folder"):
        train(cfg, user, print_every_s=None)
    assert sorted(p.name for p in user.iterdir()) == ["notes.txt"]
    run = train(cfg, tmp_path / "run", print_every_s=None)
    with pytest.raises(FileExistsError, match="finished run"):
        train(cfg, run, print_every_s=None)
    other = run_config(method="ppo", timesteps=256, seed=7, **TINY)
    with pytest.raises(FileExistsError, match="another config"):
        train(other, run, print_every_s=None)
    train(other, run, print_every_s=None, overwrite=True)
    assert json.loads((run / "config.json").read_text())["algo"]["seed"] == 7
    train(cfg, user, print_every_s=None, overwrite=True)
    assert not (user / "notes.txt").exists() and status(user) == "finished"
    assert cli_main(["train", "--method", "ppo", "--timesteps", "256", "--out", ""]) == 2
    with pytest.raises(ValueError, match="kappa"):
        train(run_config(method="rc", kappa=float("nan"), **TINY), tmp_path / "nan", print_every_s=None)
    assert not (tmp_path / "nan").exists()  # validated before anything was created
    (tmp_path / "file").write_text("x")
    with pytest.raises(FileExistsError, match="not a folder"):
        train(cfg, tmp_path / "file", print_every_s=None)


def test_demo_train_never_deletes_user_files(tmp_path):
    mine = tmp_path / "demo" / "runs" / "ppo"
    mine.mkdir(parents=True)
    (mine / "thesis.tex").write_text("years of work")
    assert (
        cli_main(
            [
                "demo",
                "--train",
                "--timesteps",
                "64",
                "--ft-timesteps",
                "64",
                "--episodes",
                "1",
                "--out",
                str(tmp_path / "demo"),
            ]
        )
        == 2
    )
    assert (mine / "thesis.tex").read_text() == "years of work"


# ---------------------------------------------------------------------- probe dataset keys


def test_probe_datasets_are_keyed_by_content_not_folder_name(tmp_path):
    from forl_ma.probes.loading import load_target
    from forl_ma.probes.pipeline import dataset_for, target_key

    a = train(
        run_config(method="rc", horizon=2, timesteps=256, seed=0, **TINY), tmp_path / "a" / "run", print_every_s=None
    )
    b = train(
        run_config(method="rc", horizon=2, timesteps=256, seed=1, **TINY), tmp_path / "b" / "run", print_every_s=None
    )
    shutil.copytree(a, tmp_path / "copy")
    ta, tb, tc = (load_target(str(p)) for p in (a, b, tmp_path / "copy"))
    assert ta.label == tb.label == "run"
    assert target_key(ta) != target_key(tb)
    assert target_key(ta) == target_key(tc)  # same content, other folder
    shared = tmp_path / "data"
    ds_a = dataset_for(ta, 40, 20, 20, dataset_dir=shared, progress=False)
    ds_b = dataset_for(tb, 40, 20, 20, dataset_dir=shared, progress=False)  # not a's data under b's name
    assert ds_b.meta["target_key"] == target_key(tb) != ds_a.meta["target_key"]
    assert not np.array_equal(
        ds_a.get("train", ta.env.possible_agents[0]).actions, ds_b.get("train", tb.env.possible_agents[0]).actions
    )
    for t in (ta, tb, tc):
        t.env.close()
