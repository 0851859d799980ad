"""The per-rollout hook of train() and clean stops (the hook's StopTraining or a stop event),
also from a thread other than the main one, as Ray Tune runs a trainable."""

from __future__ import annotations

import json
import threading

from forl_ma.runs.callbacks import StopTraining
from forl_ma.runs.run_folder import latest_checkpoint, status
from forl_ma.runs.training import load_run, resume, train
from tests.configs import run_config

TINY = dict(n_envs=1, net_arch=[32, 32], algo_kwargs=dict(n_steps=256, batch_size=64, n_epochs=1))


def _rows(run):
    return json.loads((run / "metrics.json").read_text())


def _in_thread(fn) -> None:
    errors: list[BaseException] = []

    def target():
        try:
            fn()
        except BaseException as exc:  # re-raised in the test's thread
            errors.append(exc)

    t = threading.Thread(target=target)
    t.start()
    t.join(timeout=300)
    assert not t.is_alive()
    if errors:
        raise errors[0]


def test_hook_gets_every_row_after_its_update(tmp_path):
    seen: list[dict] = []
    run = train(
        run_config(method="rc", horizon=2, timesteps=768, **TINY),
        tmp_path / "r",
        print_every_s=None,
        on_rollout=seen.append,
    )
    assert seen == _rows(run)
    assert [r["timesteps"] for r in seen] == [256, 512, 768]
    # every row, the first included, carries the losses of the update that followed its rollout
    assert all("entropy_loss" in r and "entropy_executed" in r for r in seen)
    assert {"ep_r_env", "ep_r_pred", "IF_2"} <= set(seen[-1])


def test_hook_stop_in_a_thread_leaves_a_stopped_loadable_run(tmp_path):
    out = tmp_path / "s"

    def hook(row):
        if row["timesteps"] == 512:
            raise StopTraining

    _in_thread(
        lambda: train(run_config(method="ppo", timesteps=1024, **TINY), out, print_every_s=None, on_rollout=hook)
    )
    assert status(out) == "stopped"
    assert json.loads((out / "run.json").read_text())["timesteps"] == 512
    assert int(latest_checkpoint(out).name) == 512 and (out / "model.zip").exists()
    _, model = load_run(out)
    assert model.num_timesteps == 512
    assert [r["timesteps"] for r in _rows(out)] == [256, 512]
    resume(out, print_every_s=None)
    assert status(out) == "finished"
    assert [r["timesteps"] for r in _rows(out)] == [256, 512, 768, 1024]


def test_stop_event_set_by_another_thread(tmp_path):
    out = tmp_path / "e"
    stop, first_row = threading.Event(), threading.Event()
    worker = threading.Thread(
        target=train,
        args=(run_config(method="ppo", timesteps=100_000, **TINY), out),
        kwargs=dict(print_every_s=None, stop=stop, on_rollout=lambda row: first_row.set()),
    )
    worker.start()
    assert first_row.wait(timeout=120)
    stop.set()
    worker.join(timeout=120)
    assert not worker.is_alive()
    assert status(out) == "stopped"
    step = int(latest_checkpoint(out).name)
    assert 256 <= step < 100_000 and step % 256 == 0
    assert load_run(out)[1].num_timesteps == step == _rows(out)[-1]["timesteps"]
