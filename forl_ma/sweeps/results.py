"""A sweep's results: one table of trials, a summary over seeds, frontier plots.

Written into the sweep folder:

* ``results.csv`` / ``results.json``: one row per finished trial: ``id``, the swept values,
  ``timesteps``, the evaluation's ``r_env_mean`` / ``r_env_std`` (over its episodes) and
  ``IF_h`` (discrete actions) or ``ERR_h`` (continuous), training wall time and steps/s;
* ``summary.csv`` / ``summary.json``: one row per setting (the swept values except the seed):
  ``n`` (seeds), and for each score its mean and standard deviation over the seeds
  (``r_env_mean`` → ``r_env``, ``r_env_std_seeds``; ``IF_5`` → ``IF_5``, ``IF_5_std``);
* ``frontier_<weight>.png`` for each swept FoRL weight (κ ``kappa``, λ ``lam``, α ``alpha``,
  also as a dotted key ending in one of them): r_env against IF(h) at the largest horizon,
  one point per weight value (mean ± std over seeds, labelled with the weight), one line per
  setting of the other swept values (paper Figure 1).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from forl_ma.sweeps.spec import Trial
from forl_ma.sweeps.trial import read_result, trial_dir
from forl_ma.utils import write_csv_atomic, write_figure_atomic, write_json_atomic

__all__ = ["WEIGHTS", "collect", "format_summary", "frontier_plots", "summarise", "write_results"]

#: the FoRL / baseline weights a frontier is drawn against
WEIGHTS = ("kappa", "lam", "alpha")
_SEEDS = ("seed", "algo.seed")


def collect(sweep_dir: str | Path, trials: Iterable[Trial]) -> list[dict[str, Any]]:
    """One flat row per finished trial of ``trials`` (unfinished ones are left out)."""
    rows = []
    for trial in trials:
        result = read_result(trial_dir(sweep_dir, trial.id))
        if result is None:
            continue
        row: dict[str, Any] = {"id": trial.id, **{k: _cell(v) for k, v in trial.params.items()}}
        row["timesteps"] = result.get("timesteps")
        row["r_env_mean"] = result["r_env_mean"]
        row["r_env_std"] = result["r_env_std"]
        for name in ("IF", "ERR"):
            for h, v in sorted((result.get(name) or {}).items(), key=lambda kv: int(kv[0])):
                row[f"{name}_{h}"] = v
        row["train_wall_s"] = result.get("train_wall_s")
        row["train_steps_per_s"] = result.get("train_steps_per_s")
        rows.append(row)
    return rows


def summarise(rows: Sequence[dict[str, Any]], params: Sequence[str]) -> list[dict[str, Any]]:
    """Mean and standard deviation over seeds per setting of the other ``params``.

    Args:
        rows: from :func:`collect`.
        params: the swept names (the seed axes among them are averaged over).
    Returns:
        one row per setting, in first-seen order.
    """
    keys = [p for p in params if p not in _SEEDS]
    scores = [k for k in _score_columns(rows)]
    groups: dict[tuple, list[dict]] = {}
    for row in rows:
        groups.setdefault(tuple(_hashable(row.get(k)) for k in keys), []).append(row)
    out = []
    for members in groups.values():
        summary: dict[str, Any] = {k: members[0].get(k) for k in keys}
        summary["n"] = len(members)
        for col in scores:
            values = np.array([m[col] for m in members if _is_number(m.get(col))], dtype=float)
            name = "r_env" if col == "r_env_mean" else col
            std_name = "r_env_std_seeds" if col == "r_env_mean" else f"{col}_std"
            summary[name] = float(values.mean()) if values.size else None
            summary[std_name] = float(values.std()) if values.size else None
        out.append(summary)
    return out


def write_results(sweep_dir: str | Path, trials: Sequence[Trial]) -> tuple[list[dict], list[dict], list[Path]]:
    """Collect, summarise and plot; write the tables and PNGs into ``sweep_dir``.

    Returns:
        ``(rows, summary, plots)``.
    """
    sweep_dir = Path(sweep_dir)
    rows = collect(sweep_dir, trials)
    params = list(dict.fromkeys(k for t in trials for k in t.params))
    summary = summarise(rows, params)
    write_csv_atomic(sweep_dir / "results.csv", rows)
    write_json_atomic(sweep_dir / "results.json", rows, nan_as_null=True)
    write_csv_atomic(sweep_dir / "summary.csv", summary)
    write_json_atomic(sweep_dir / "summary.json", summary, nan_as_null=True)
    plots = frontier_plots(sweep_dir, summary, params) if summary else []
    return rows, summary, plots


def frontier_plots(sweep_dir: str | Path, summary: Sequence[dict], params: Sequence[str]) -> list[Path]:
    """``frontier_<weight>.png`` for each swept weight (see the module docstring).

    Returns:
        the files written (none when no weight is swept or no IF/ERR column exists).
    """
    import matplotlib  # optional heavy dependency, only for the plots

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    forecast_cols = [c for c in _score_columns(summary) if c.startswith(("IF_", "ERR_"))]
    if not forecast_cols:
        return []
    fcol = max(forecast_cols, key=lambda c: int(c.rsplit("_", 1)[1]))
    written = []
    for weight in [p for p in params if p.rsplit(".", 1)[-1] in WEIGHTS and p not in _SEEDS]:
        others = [p for p in params if p not in _SEEDS and p != weight]
        lines: dict[tuple, list[dict]] = {}
        for row in summary:
            if _is_number(row.get(weight)) and _is_number(row.get(fcol)) and _is_number(row.get("r_env")):
                lines.setdefault(tuple(_hashable(row.get(k)) for k in others), []).append(row)
        if not lines:
            continue
        fig, ax = plt.subplots(figsize=(6, 4.5))
        for key, members in lines.items():
            members = sorted(members, key=lambda r: r[weight])
            x = [r[fcol] * (100 if fcol.startswith("IF") else 1) for r in members]
            xerr = [(r.get(f"{fcol}_std") or 0) * (100 if fcol.startswith("IF") else 1) for r in members]
            y = [r["r_env"] for r in members]
            yerr = [r.get("r_env_std_seeds") or 0 for r in members]
            label = ", ".join(f"{k}={v}" for k, v in zip(others, key)) or None
            ax.errorbar(x, y, xerr=xerr, yerr=yerr, marker="o", capsize=3, label=label)
            for r, xi, yi in zip(members, x, y):
                ax.annotate(f"{r[weight]:g}", (xi, yi), textcoords="offset points", xytext=(4, 4), fontsize=8)
        h = fcol.rsplit("_", 1)[1]
        ax.set_xlabel(f"IF({h}) [%]" if fcol.startswith("IF") else f"ERR({h})")
        ax.set_ylabel("r_env (evaluation, mean ± std over seeds)")
        ax.set_title(f"frontier over {weight}")
        if any(k for k in lines):
            ax.legend(fontsize=7)
        fig.tight_layout()
        path = Path(sweep_dir) / f"frontier_{weight.replace('.', '_')}.png"
        write_figure_atomic(fig, path, dpi=120)
        plt.close(fig)
        written.append(path)
    return written


def format_summary(summary: Sequence[dict], params: Sequence[str]) -> str:
    """The summary as an aligned text table: the setting, ``n``, r_env and IF/ERR as mean ± std."""
    keys = [p for p in params if p not in _SEEDS]
    scores = [c for c in _score_columns(summary) if c.startswith(("IF_", "ERR_"))]
    header = [*keys, "n", "r_env", *scores]
    lines = [header]
    for row in summary:
        cells = [str(row.get(k)) for k in keys] + [str(row["n"]), _pm(row.get("r_env"), row.get("r_env_std_seeds"))]
        for c in scores:
            scale = 100 if c.startswith("IF") else 1
            cells.append(_pm(row.get(c), row.get(f"{c}_std"), scale))
        lines.append(cells)
    widths = [max(len(line[i]) for line in lines) for i in range(len(header))]
    return "\n".join("  ".join(cell.ljust(w) for cell, w in zip(line, widths)) for line in lines)


def _score_columns(rows: Sequence[dict]) -> list[str]:
    cols: list[str] = []
    for row in rows:
        for k in row:
            if (k == "r_env_mean" or k.startswith(("IF_", "ERR_"))) and not k.endswith("_std") and k not in cols:
                cols.append(k)
    return cols


def _pm(mean: Any, std: Any, scale: float = 1.0) -> str:
    if not _is_number(mean):
        return "-"
    return f"{scale * mean:.2f} ± {scale * (std or 0.0):.2f}"


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _cell(v: Any) -> Any:
    """A table cell: lists and tables as their JSON-ish text."""
    return v if isinstance(v, (int, float, str, bool)) or v is None else str(v)


def _hashable(v: Any) -> Any:
    return v if isinstance(v, (int, float, str, bool)) or v is None else str(v)
