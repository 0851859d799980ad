"""The demo's Table 4 rows (``forl-ma demo``: fixed-time, PPO and FoRL L = 5 lights with and
without GLOSA, FoRL fine-tuned under GLOSA) on the shipped checkpoints, under any GLOSA
configuration: the demo pins the paper's variant (``glosa_table.GLOSA_DEFAULTS``); this runs
the same rows with ``--glosa`` (JSON ``GlosaConfig`` fields replacing the pinned ones), e.g.
the library default::

    python benchmarks/glosa_demo_rows.py --glosa '{"advisory": "queue_aware", "range_m": null}'

Prints the table (mean ± std over ``--episodes`` 1200 s episodes, env seeds 1000, 1001, ...)
and how FoRL L = 5 + GLOSA + FT compares with PPO; writes ``table.csv``, ``episodes.csv`` and
``summary.json`` under ``--out`` (default ``results/glosa_demo_rows``), atomically. No training.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from forl_ma.experiments.demo import CHECKPOINTS, EPISODE_SECONDS, ROWS, row_settings
from forl_ma.experiments.glosa_table import GLOSA_DEFAULTS, LABELS, evaluate_row, format_table, summarise
from forl_ma.runs.training import load_run
from forl_ma.utils import write_csv_atomic, write_json_atomic


def compare(table: list[dict], a: str = "forl5_glosa_ft", b: str = "ppo") -> dict:
    """Relative differences of row ``a`` to row ``b`` (negative: ``a`` lower), per metric."""
    by = {t["row"]: t for t in table}
    out = {}
    for k in ("mean_waiting_time_s", "total_co2_kg", "stops_per_vehicle", "mean_travel_time_s"):
        out[k] = by[a][k] / by[b][k] - 1.0 if by[b][k] else float("nan")
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--glosa", default="{}", help="JSON GlosaConfig fields replacing the demo's pinned ones")
    p.add_argument("--episodes", type=int, default=4)
    p.add_argument("--checkpoints", default=str(CHECKPOINTS))
    p.add_argument("--out", default="results/glosa_demo_rows")
    a = p.parse_args(argv)
    try:
        overrides = json.loads(a.glosa)
    except json.JSONDecodeError as exc:
        p.error(f"--glosa is not JSON: {exc}")
    if not isinstance(overrides, dict):
        p.error("--glosa must be a JSON object of GlosaConfig fields")
    if a.episodes < 1:
        p.error("--episodes must be >= 1")
    glosa = {**GLOSA_DEFAULTS, **overrides}
    source = Path(a.checkpoints)
    models = {n: load_run(source / n) for n in sorted({m for m in ROWS.values() if m})}
    episodes = []
    t0 = time.time()
    for row, name in ROWS.items():
        config, model = models[name] if name else (None, None)
        eps, _ = evaluate_row(
            row,
            model,
            glosa,
            episodes=a.episodes,
            eval_seed=1000,
            episode_seconds=EPISODE_SECONDS,
            **row_settings(config),
        )
        episodes.extend(eps)
        print(f"   {LABELS[row]:<28} {len(eps)} episodes ({time.time() - t0:.0f} s)", flush=True)
    table = summarise(episodes, list(ROWS))
    text = format_table(table)
    rel = compare(table)
    print("\n" + text)
    print("FoRL L=5 + GLOSA + FT vs PPO: " + ", ".join(f"{k} {100 * v:+.1f} %" for k, v in rel.items()))
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    write_csv_atomic(out / "episodes.csv", episodes)
    write_csv_atomic(out / "table.csv", table)
    write_json_atomic(
        out / "summary.json",
        {"table": table, "table_text": text, "forl5_glosa_ft_vs_ppo": rel, "glosa": glosa, "argv": sys.argv},
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
