"""The local sweep engine: each trial in its own process, as many at once as there are cores.

Each trial runs as ``python -m forl_ma.sweeps.trial TRIAL_DIR`` with one torch thread
(``OMP_NUM_THREADS=1``; a trial's config sets ``torch_threads``, 1 by default) and its output
in ``TRIAL_DIR/log.txt``. A trial takes :func:`~forl_ma.sweeps.trial.trial_cpus` CPUs (its env
worker processes: a SUMO trial runs one simulation per worker process); trials start while
their CPUs fit into ``jobs``.

Resuming: finished trials (``result.json``) are skipped; the others are started again and
continue from their run folder's last checkpoint. Kill the sweep at any moment (even with
SIGKILL to its whole process group) and run the same command again. Ctrl-C or SIGTERM stops
the running trials with SIGTERM, which each trial's training treats as an interrupt (saved,
resumable).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from forl_ma.runs.run_folder import signals_as_interrupt
from forl_ma.sweeps.spec import Trial
from forl_ma.sweeps.trial import read_result, trial_cpus, trial_dir

__all__ = ["SweepOutcome", "run_local"]

#: seconds between checks of the running trials
POLL_S = 0.2


@dataclass
class SweepOutcome:
    """What a sweep engine did: trial ids skipped (already finished), finished now, failed."""

    skipped: list[str]
    finished: list[str]
    failed: list[str]


def run_local(
    sweep_dir: str | Path,
    trials: Sequence[Trial],
    jobs: int | None = None,
    log: Callable[[str], None] = print,
) -> SweepOutcome:
    """Run the trials not finished yet, at most ``jobs`` CPUs' worth at once.

    Args:
        sweep_dir: the sweep folder (trial folders prepared by
            :func:`~forl_ma.sweeps.trial.prepare_trial`).
        trials: the sweep's trials.
        jobs: CPUs to fill (default: the machine's core count).
        log: where progress lines go.
    Returns:
        the trial ids skipped, finished and failed.
    Raises:
        KeyboardInterrupt: after Ctrl-C / SIGTERM, once the running trials have saved.
    """
    jobs = max(1, int(jobs or os.cpu_count() or 1))
    sweep_dir = Path(sweep_dir)
    skipped = [t.id for t in trials if read_result(trial_dir(sweep_dir, t.id)) is not None]
    queue = [t for t in trials if t.id not in skipped]
    outcome = SweepOutcome(skipped=skipped, finished=[], failed=[])
    total = len(trials)
    if skipped:
        log(f"sweep: {len(skipped)} of {total} trials already finished, skipped")
    running: dict[str, tuple[subprocess.Popen, Trial, int, float]] = {}
    env = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    with signals_as_interrupt():
        try:
            while queue or running:
                used = sum(cpus for _, _, cpus, _ in running.values())
                while queue and (not running or used + min(trial_cpus(queue[0].config), jobs) <= jobs):
                    trial = queue.pop(0)
                    cpus = min(trial_cpus(trial.config), jobs)
                    running[trial.id] = (_start(sweep_dir, trial, env), trial, cpus, time.time())
                    used += cpus
                    log(f"sweep: start  {trial.id} ({trial.label}) [{_counts(outcome, running, total)}]")
                time.sleep(POLL_S)
                for tid, (proc, trial, _, t0) in list(running.items()):
                    if proc.poll() is None:
                        continue
                    del running[tid]
                    result = read_result(trial_dir(sweep_dir, tid))
                    wall = time.time() - t0
                    if proc.returncode == 0 and result is not None:
                        outcome.finished.append(tid)
                        log(
                            f"sweep: done   {tid} ({trial.label}) in {wall:.0f} s: {_score(result)} "
                            f"[{_counts(outcome, running, total)}]"
                        )
                    else:
                        outcome.failed.append(tid)
                        log(
                            f"sweep: FAILED {tid} ({trial.label}), exit {proc.returncode}; see "
                            f"{trial_dir(sweep_dir, tid) / 'log.txt'} [{_counts(outcome, running, total)}]"
                        )
        except KeyboardInterrupt:
            _stop_all(running)
            raise
    return outcome


def _start(sweep_dir: Path, trial: Trial, env: dict) -> subprocess.Popen:
    directory = trial_dir(sweep_dir, trial.id)
    with open(directory / "log.txt", "ab") as out:
        return subprocess.Popen(
            [sys.executable, "-m", "forl_ma.sweeps.trial", str(directory)],
            stdout=out,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            env=env,
        )


def _stop_all(running: dict) -> None:
    """SIGTERM every running trial (each saves its run folder), then wait for them."""
    for proc, *_ in running.values():
        if proc.poll() is None:
            proc.send_signal(signal.SIGTERM)
    for proc, *_ in running.values():
        try:
            proc.wait(timeout=120)
        except subprocess.TimeoutExpired:
            proc.kill()


def _counts(outcome: SweepOutcome, running: dict, total: int) -> str:
    done = len(outcome.skipped) + len(outcome.finished)
    failed = f", {len(outcome.failed)} failed" if outcome.failed else ""
    return f"{done}/{total} done, {len(running)} running{failed}"


def _score(result: dict) -> str:
    """``r_env 12.3 ± 4.5, IF(5) 41.0%``: the trained policy's evaluation."""
    parts = [f"r_env {result['r_env_mean']:.1f} ± {result['r_env_std']:.1f}"]
    for name in ("IF", "ERR"):
        values = result.get(name) or {}
        if values:
            h = max(values, key=int)
            v = values[h]
            parts.append(f"IF({h}) {100 * v:.1f}%" if name == "IF" else f"ERR({h}) {v:.3f}")
    return ", ".join(parts)
