"""One sweep trial: train (or resume) its run folder, then score the trained policy.

A trial folder ``SWEEP/trials/<id>/`` holds ``trial.json`` (id, swept values, the resolved
``config.json`` of the run, evaluation options, checkpoint interval), ``run/`` (the run folder
that :func:`~forl_ma.runs.training.train` writes), ``log.txt`` (the trial process's output,
local engine) and, once done, ``result.json``. A trial is *finished* when ``result.json``
exists; otherwise running it again continues where it stopped: a run folder that is
interrupted, stopped or dead is resumed from its last checkpoint (the run folder's own
resume), a finished run is only evaluated.

The score is the trained policy's: :func:`~forl_ma.runs.evaluation.evaluate_policy` on the
final checkpoint (deterministic by default, seeds ``evaluation.seed + i``), not the training
rows, which describe the policy before each update.

``run/eval.json`` holds the evaluation as ``forl-ma evaluate`` writes it.
``python -m forl_ma.sweeps.trial TRIAL_DIR`` runs one trial (what the local engine starts).
"""

from __future__ import annotations

import json
import sys
import threading
import time
from pathlib import Path
from typing import Any

from forl_ma.runs.callbacks import RolloutHook
from forl_ma.runs.config import RunConfig
from forl_ma.runs.evaluation import evaluate_policy
from forl_ma.runs.run_folder import status
from forl_ma.runs.training import load_run, train
from forl_ma.sweeps.spec import Trial
from forl_ma.utils import write_json_atomic

__all__ = [
    "RESULT_FILE",
    "TRIAL_FILE",
    "prepare_trial",
    "read_json",
    "read_result",
    "read_trial",
    "run_trial",
    "trial_command",
    "trial_cpus",
    "trial_dir",
]

TRIAL_FILE = "trial.json"
RESULT_FILE = "result.json"
RUN_DIR = "run"
#: the evaluation's keys copied into ``result.json`` (its per-episode lists stay in ``eval``)
_EVAL_KEYS = ("r_env_mean", "r_env_std", "episode_length_mean", "IF", "ERR")


def read_json(path: Path) -> Any:
    """The parsed JSON file at ``path``; None when it is missing or not JSON (a reader racing a
    writer never sees half a file: every writer here renames a complete file into place)."""
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return None


def trial_dir(sweep_dir: str | Path, trial_id: str) -> Path:
    """``SWEEP/trials/<id>``."""
    return Path(sweep_dir) / "trials" / trial_id


def trial_cpus(config: RunConfig) -> int:
    """CPUs a trial occupies: one per env worker process (SUMO envs: one simulation each), else one."""
    config = config.resolved()
    return int(config.algo.n_envs) if config.algo.subprocess else 1


def prepare_trial(sweep_dir: str | Path, trial: Trial, checkpoint_every: int) -> Path:
    """Create the trial folder with its ``trial.json`` (kept when it is already there: the id
    is a hash of the same content). Returns the folder."""
    directory = trial_dir(sweep_dir, trial.id)
    if not (directory / TRIAL_FILE).is_file():
        directory.mkdir(parents=True, exist_ok=True)
        write_json_atomic(directory / TRIAL_FILE, {**trial.to_dict(), "checkpoint_every": int(checkpoint_every)})
    return directory


def read_trial(directory: str | Path) -> dict[str, Any]:
    """``trial.json`` of a trial folder, its ``config`` as a :class:`RunConfig`.

    Raises:
        FileNotFoundError: not a trial folder.
    """
    data = read_json(Path(directory) / TRIAL_FILE)
    if not isinstance(data, dict):
        raise FileNotFoundError(f"{directory} is not a sweep trial folder (no readable {TRIAL_FILE})")
    data["config"] = RunConfig.from_dict(data["config"], source=str(Path(directory) / TRIAL_FILE))
    return data


def read_result(directory: str | Path) -> dict[str, Any] | None:
    """The trial's ``result.json`` (None while it is not finished)."""
    data = read_json(Path(directory) / RESULT_FILE)
    return data if isinstance(data, dict) else None


def run_trial(
    directory: str | Path,
    on_rollout: RolloutHook | None = None,
    stop: threading.Event | None = None,
    print_every_s: float | None = None,
) -> dict[str, Any] | None:
    """Train (or continue) and evaluate the trial in ``directory``; write ``result.json``.

    Args:
        directory: a trial folder made by :func:`prepare_trial`.
        on_rollout, stop: passed to :func:`~forl_ma.runs.training.train` (Ray Tune's reports
            and stops).
        print_every_s: training progress lines.
    Returns:
        the result (also when it was already there), or None when the training was stopped
        before its end (the run folder then says ``"stopped"`` and a later call resumes it).
    """
    directory = Path(directory)
    done = read_result(directory)
    if done is not None:
        return done
    trial = read_trial(directory)
    run = directory / RUN_DIR
    if not ((run / "run.json").is_file() and status(run) == "finished"):
        train(
            trial["config"],
            run,
            print_every_s=print_every_s,
            checkpoint_every=trial["checkpoint_every"],
            on_rollout=on_rollout,
            stop=stop,
            command=trial_command(directory),  # not the sweep's or a Ray worker's argv
        )
        if status(run) != "finished":
            return None
    t0 = time.time()
    config, model = load_run(run)
    evaluation = evaluate_policy(model, config.env, **trial["evaluation"])
    # the run's final evaluation row, where `forl-ma evaluate` puts it
    write_json_atomic(run / "eval.json", {"run": str(run), "config": config.to_dict(), **evaluation})
    record = read_json(run / "run.json") or {}
    result = {
        "id": trial["id"],
        "params": trial["params"],
        "status": "finished",
        "run": RUN_DIR,
        "timesteps": int(model.num_timesteps),
        "train_wall_s": record.get("wall_s"),
        "train_steps_per_s": record.get("steps_per_s"),
        "eval_wall_s": round(time.time() - t0, 1),
        **{k: evaluation[k] for k in _EVAL_KEYS if k in evaluation},
        "eval": evaluation,
    }
    write_json_atomic(directory / RESULT_FILE, result)
    return result


def trial_command(directory: str | Path) -> list[str]:
    """The command that runs (or continues) the trial in ``directory`` on its own, whichever
    engine started it: what its run's ``run.json`` records."""
    return [sys.executable, "-m", "forl_ma.sweeps.trial", str(Path(directory).resolve())]


def main(argv: list[str] | None = None) -> int:
    """``python -m forl_ma.sweeps.trial TRIAL_DIR``: run one trial; exit 0 when finished."""
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1:
        print("usage: python -m forl_ma.sweeps.trial TRIAL_DIR", file=sys.stderr)
        return 2
    result = run_trial(args[0], print_every_s=30.0)
    return 0 if result is not None else 1


if __name__ == "__main__":
    raise SystemExit(main())
