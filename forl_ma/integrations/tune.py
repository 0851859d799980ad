"""Ray Tune as a sweep engine: the same trials as :mod:`forl_ma.sweeps.local`, as Tune trials.

``forl-ma sweep SPEC --ray local|auto|ADDRESS`` (or :func:`run_tune`) runs each unfinished
trial of a sweep as one Tune trial of :class:`FoRLTrainable`:

* the trial trains into its sweep trial folder, an absolute path ``SWEEP/trials/<id>/run``
  (the same layout as the local engine, so both give the same table; on a multi-node cluster
  ``SWEEP`` must be on a shared filesystem), Tune's own files under ``SWEEP/ray``;
* one Tune result per rollout, streamed from :func:`~forl_ma.runs.training.train`'s
  ``on_rollout`` hook (``timesteps``, ``ep_r_env``, ``ep_r_pred``, ``IF_h`` ... of the metrics
  row, see :mod:`forl_ma.runs.callbacks`), so schedulers (ASHA on ``ep_r_env``) and stoppers
  act while it trains; the last result is the trained policy's evaluation (``r_env_mean``,
  ``IF_h``) with ``done``;
* Tune checkpoints hold the run folder's latest checkpoint (a Tune checkpoint is requested
  whenever the run writes a new one, and at the end), so a trial whose run folder is gone
  (another node) restarts from it; the run folder's own resume does the rest;
* CPUs per trial are declared (:func:`~forl_ma.sweeps.trial.trial_cpus`: one per env worker
  process, so a SUMO trial runs one simulation per process);
* a trial Tune stops (a stopper, a scheduler, the end of the experiment) sets ``train``'s stop
  event in :meth:`FoRLTrainable.cleanup` and waits: the run folder is left complete, loadable
  and ``"stopped"``; running the sweep again resumes it.

Requires ``pip install "forl-ma[ray]"``; ray is imported only when a function here needs it
(this module loads without it), the Tune classes are made by :func:`trainable_class`.
"""

from __future__ import annotations

import os
import queue
import shutil
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from forl_ma.runs.run_folder import latest_checkpoint
from forl_ma.sweeps.local import SweepOutcome
from forl_ma.sweeps.spec import Trial
from forl_ma.sweeps.trial import RUN_DIR, read_result, read_trial, run_trial, trial_cpus, trial_dir
from forl_ma.utils import write_json_atomic

__all__ = ["TrialTrainable", "connect", "run_tune", "trainable_class"]

_CHECKPOINT_SUBDIR = "run_checkpoint"


def _numbers(row: Mapping[str, Any]) -> dict[str, Any]:
    """The numeric entries of a metrics row or result (Tune's loggers take scalars)."""
    out: dict[str, Any] = {}
    for k, v in row.items():
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            continue
        out[k] = v
    return out


def _score(result: Mapping[str, Any]) -> dict[str, Any]:
    """A trial result as one flat Tune result: ``r_env_mean``, ``r_env_std``, ``IF_h`` / ``ERR_h``."""
    out = {k: result[k] for k in ("r_env_mean", "r_env_std", "timesteps") if k in result}
    for name in ("IF", "ERR"):
        for h, v in (result.get(name) or {}).items():
            out[f"{name}_{h}"] = v
    return out


class TrialTrainable:
    """One sweep trial as a Tune trainable (config: ``{"trial": {"dir": str, "cpus": int}}``);
    the methods of ``ray.tune.Trainable`` that :func:`trainable_class` combines with it.

    ``train`` runs in a thread of the trainable's actor; each :meth:`step` returns the next
    metrics row (blocking until it exists), the last one the evaluation with ``done``.
    """

    def setup(self, config: dict) -> None:
        self._dir = Path(config["trial"]["dir"])
        self._results: queue.Queue = queue.Queue()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._saved: str | None = None  # the run checkpoint the last Tune checkpoint holds

    def _run(self) -> None:
        try:
            result = run_trial(self._dir, on_rollout=lambda row: self._results.put(("row", row)), stop=self._stop)
            self._results.put(("done", result))
        except BaseException as exc:  # handed to step(), which raises it in Tune's thread
            self._results.put(("error", exc))

    def step(self) -> dict:
        if self._thread is None:  # started here, not in setup: a restore (load_checkpoint) comes first
            self._thread = threading.Thread(target=self._run, name="forl-train", daemon=True)
            self._thread.start()
        kind, value = self._results.get()
        if kind == "row":
            latest = latest_checkpoint(self._dir / RUN_DIR)
            fresh = latest is not None and latest.name != self._saved  # a Tune checkpoint only then
            return {**_numbers(value), "forl_trial": self._dir.name, "should_checkpoint": fresh}
        if kind == "error":
            raise value
        if value is None:  # stopped before its end (our own stop event)
            return {"done": True, "forl_trial": self._dir.name, "stopped": True}
        return {**_score(value), "done": True, "forl_trial": self._dir.name}

    def cleanup(self) -> None:
        """Tune's stop: end the training thread cleanly (status ``"stopped"``, run folder saved) and wait."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join()

    def save_checkpoint(self, checkpoint_dir: str) -> None:
        """Copy the run folder's latest checkpoint (again when training replaced it meanwhile)."""
        for _ in range(20):
            latest = latest_checkpoint(self._dir / RUN_DIR)
            if latest is None:
                return
            target = Path(checkpoint_dir) / _CHECKPOINT_SUBDIR
            shutil.rmtree(target, ignore_errors=True)
            try:
                shutil.copytree(latest, target / latest.name)
            except (shutil.Error, FileNotFoundError):
                continue  # the training thread switched to a newer checkpoint while we copied
            self._saved = latest.name
            return
        raise RuntimeError(f"could not copy a stable checkpoint of {self._dir / RUN_DIR}")

    def load_checkpoint(self, checkpoint: Any) -> None:
        """Rebuild the run folder from a Tune checkpoint when it is gone (else its own is newer)."""
        run = self._dir / RUN_DIR
        saved = Path(checkpoint) / _CHECKPOINT_SUBDIR if checkpoint else None
        if saved is None or not saved.is_dir() or latest_checkpoint(run) is not None:
            return
        step_dir = max(saved.iterdir(), key=lambda p: p.name)
        trial = read_trial(self._dir)
        shutil.copytree(step_dir, run / "checkpoints" / step_dir.name, dirs_exist_ok=True)
        write_json_atomic(run / "checkpoints" / "latest.json", {"step": int(step_dir.name), "dir": step_dir.name})
        write_json_atomic(run / "config.json", trial["config"].to_dict())
        write_json_atomic(run / "run.json", {"status": "interrupted", "checkpoint_step": int(step_dir.name)})


def trainable_class() -> type:
    """``FoRLTrainable``: :class:`TrialTrainable` as a ``ray.tune.Trainable``."""
    from ray import tune  # optional heavy dependency

    return type("FoRLTrainable", (TrialTrainable, tune.Trainable), {})


class _ProgressLines:
    """One line per started, finished, stopped or failed Tune trial (a ``tune.Callback``'s methods)."""

    def __init__(self, labels: Mapping[str, str], log: Callable[[str], None]):
        self.labels, self.log = dict(labels), log

    def __getstate__(self) -> dict:  # Tune pickles its callbacks with the experiment state; ``log`` stays here
        return {"labels": self.labels}

    def __setstate__(self, state: dict) -> None:
        self.labels, self.log = state["labels"], print

    def _name(self, trial) -> str:
        tid = Path(trial.config["trial"]["dir"]).name
        return f"{tid} ({self.labels.get(tid, '')})"

    def on_trial_start(self, iteration, trials, trial, **info):
        self.log(f"sweep[ray]: start  {self._name(trial)}")

    def on_trial_complete(self, iteration, trials, trial, **info):
        r = trial.last_result or {}
        score = f"r_env {r['r_env_mean']:.1f}" if "r_env_mean" in r else "stopped"
        self.log(f"sweep[ray]: done   {self._name(trial)}: {score}")

    def on_trial_error(self, iteration, trials, trial, **info):
        self.log(f"sweep[ray]: FAILED {self._name(trial)}; see {trial.local_path}")


def connect(address: str, num_cpus: int | None = None) -> None:
    """``ray.init`` for ``local`` (a Ray started here with ``num_cpus``, default all cores, its
    workers at normal priority unless ``RAY_worker_niceness`` says otherwise), ``auto`` (the
    running cluster) or a cluster address; trial processes get one BLAS thread."""
    import ray  # optional heavy dependency

    if ray.is_initialized():
        return
    env = {"env_vars": {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}}
    if address == "local":
        # Ray starts its worker processes at nice 15: beside any other work on the machine the
        # trials (which are the work here) would get a small share of the CPUs
        os.environ.setdefault("RAY_worker_niceness", "0")
        ray.init(num_cpus=num_cpus or os.cpu_count(), include_dashboard=False, runtime_env=env)
    else:
        ray.init(address=address, runtime_env=env)


def run_tune(
    sweep_dir: str | Path,
    trials: Sequence[Trial],
    address: str = "local",
    log: Callable[[str], None] = print,
    num_cpus: int | None = None,
    stop: Mapping[str, Any] | Callable | None = None,
    scheduler: Any = None,
) -> SweepOutcome:
    """Run the unfinished ``trials`` of the sweep in ``sweep_dir`` as Tune trials.

    Args:
        sweep_dir: the sweep folder (trial folders prepared).
        trials: the sweep's trials.
        address: ``local``, ``auto`` or a Ray cluster address (see :func:`connect`).
        num_cpus: CPUs of a ``local`` Ray (default: all cores).
        stop: Tune's stop criterion (e.g. ``{"training_iteration": 3}``); a stopped trial's
            run folder says ``"stopped"`` and is resumed by the next run of the sweep.
        scheduler: a Tune scheduler (e.g. ASHA on ``metric="ep_r_env", mode="max"``).
    Returns:
        the trial ids skipped (already finished), finished now and failed (stopped ones are
        neither finished nor failed).
    """
    sweep_dir = Path(sweep_dir).resolve()
    skipped = [t.id for t in trials if read_result(trial_dir(sweep_dir, t.id)) is not None]
    todo = [t for t in trials if t.id not in skipped]
    outcome = SweepOutcome(skipped=skipped, finished=[], failed=[])
    if skipped:
        log(f"sweep[ray]: {len(skipped)} of {len(trials)} trials already finished, skipped")
    if not todo:
        return outcome
    from ray import tune  # optional heavy dependency

    connect(address, num_cpus)
    # num_to_keep=1 (only the run's latest checkpoint is worth keeping) makes Tune snapshot its
    # experiment state at every trial checkpoint, which it then warns about on every one
    os.environ.setdefault("TUNE_WARN_EXCESSIVE_EXPERIMENT_CHECKPOINT_SYNC_THRESHOLD_S", "0")
    space = [{"dir": str(trial_dir(sweep_dir, t.id)), "cpus": trial_cpus(t.config)} for t in todo]
    trainable = tune.with_resources(
        trainable_class(), lambda config: tune.PlacementGroupFactory([{"CPU": config["trial"]["cpus"]}])
    )
    tuner = tune.Tuner(
        trainable,
        param_space={"trial": tune.grid_search(space)},
        tune_config=tune.TuneConfig(scheduler=scheduler, reuse_actors=False),
        run_config=tune.RunConfig(
            name=time.strftime("tune-%Y%m%d-%H%M%S"),
            storage_path=str(sweep_dir / "ray"),
            stop=stop,
            verbose=0,
            callbacks=[type("ProgressLines", (_ProgressLines, tune.Callback), {})({t.id: t.label for t in todo}, log)],
            checkpoint_config=tune.CheckpointConfig(num_to_keep=1, checkpoint_at_end=True),
        ),
    )
    grid = tuner.fit()
    for i in range(len(grid)):
        result = grid[i]
        tid = Path(result.config["trial"]["dir"]).name
        if result.error is not None:
            outcome.failed.append(tid)
        elif read_result(trial_dir(sweep_dir, tid)) is not None:
            outcome.finished.append(tid)
    return outcome
