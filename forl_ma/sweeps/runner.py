"""Run a sweep: expand its spec, prepare the trial folders, run them, write the results.

Layout of a sweep folder::

    sweep.json              the spec and its trial ids (rewritten by every run of the sweep)
    trials/<id>/            one folder per trial (see forl_ma.sweeps.trial)
    results.csv / .json     finished trials (see forl_ma.sweeps.results)
    summary.csv / .json     mean ± std over seeds per setting
    frontier_<weight>.png   r_env against IF(h) over each swept weight
    ray/                    Ray Tune's storage (engine "ray" only)

Trial folders are keyed by the trial's content hash, so running a changed spec into the same
folder reuses the trials both specs share and leaves the others' folders alone; the tables
hold the current spec's trials only.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from forl_ma.integrations.tune import run_tune
from forl_ma.sweeps.local import run_local
from forl_ma.sweeps.results import format_summary, write_results
from forl_ma.sweeps.spec import SweepSpec, expand
from forl_ma.sweeps.trial import prepare_trial
from forl_ma.utils import write_json_atomic

__all__ = ["run_sweep"]


def run_sweep(
    spec: SweepSpec,
    out: str | Path,
    jobs: int | None = None,
    ray: str | None = None,
    log: Callable[[str], None] = print,
) -> dict:
    """Run every unfinished trial of ``spec`` into ``out``, then write the tables and plots.

    Args:
        spec: the sweep.
        out: the sweep folder (created; an existing one is continued).
        jobs: CPUs to fill (default: all cores): the local engine's, or those of a Ray started
            here (``ray="local"``); a running cluster's own CPUs count otherwise.
        ray: None for the local engine; ``"local"`` (a Ray instance started here), ``"auto"``
            (the running cluster) or a cluster address for Ray Tune.
        log: where progress lines go.
    Returns:
        dict with ``trials`` (ids), ``skipped``, ``finished``, ``failed``, ``rows``, ``summary``
        and ``plots`` (paths).
    """
    out = Path(out)
    trials = expand(spec)
    out.mkdir(parents=True, exist_ok=True)
    for trial in trials:
        prepare_trial(out, trial, spec.checkpoint_every)
    write_json_atomic(out / "sweep.json", {"spec": spec.to_dict(), "trials": [t.id for t in trials]})
    log(f"sweep {spec.name}: {len(trials)} trials into {out} ({'ray ' + ray if ray else 'local'})")
    if ray is None:
        outcome = run_local(out, trials, jobs=jobs, log=log)
    else:
        outcome = run_tune(out, trials, address=ray, log=log, num_cpus=jobs)
    rows, summary, plots = write_results(out, trials)
    params = list(dict.fromkeys(k for t in trials for k in t.params))
    if summary:
        log(format_summary(summary, params))
    log(
        f"sweep {spec.name}: {len(rows)}/{len(trials)} trials finished"
        + (f", {len(outcome.failed)} failed" if outcome.failed else "")
        + f"; results in {out / 'results.csv'}, summary in {out / 'summary.csv'}"
    )
    return {
        "trials": [t.id for t in trials],
        "skipped": outcome.skipped,
        "finished": outcome.finished,
        "failed": outcome.failed,
        "rows": rows,
        "summary": summary,
        "plots": plots,
    }
