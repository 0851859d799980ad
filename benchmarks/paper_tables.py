"""The paper's comparison tables over seeds: Table 1, Table 3 (FAO), Table 4a (perturbation), Table 5.

Every table is a list of rows (a method and its settings); each row is trained once per seed
(``forl-ma train``'s :func:`~forl_ma.runs.training.train`: one run folder per row and seed,
reused when finished, so an interrupted table resumes), evaluated over deterministic episodes
(:func:`~forl_ma.runs.evaluation.evaluate_policy`) and, for Tables 1, 3 and 5, probed with the
library's probes (:func:`~forl_ma.probes.pipeline.probe_target`: SAP, SAP_IS, WMU at h = 2, 5,
10, the Lipschitz proxy Q and the compression C). The tables are printed as markdown with
mean ± std over seeds and written as CSV (one row per row × seed, plus the aggregated table)
and a PNG (r_env and the h = 5 forecastability per row, with seed error bars).

Tables (paper section 4, appendix A.3):
  1   LunarLander, intersection_v0, highway continuous: PPO, FoRL RC L=2/5/10, LC L=10,
      RC+LC L=10, TERL, ExFoRL L=5 (``--env`` picks one; run it once per env).
  3   FoRL RC+LC against FoRL_FAO (no feedback) at L = 2, 5, 10: IF and SAP_IS.
  4a  intersection_v0 under perturbation ρ ∈ {0, 0.25, 0.5} (vehicles appearing 50 m before the
      stop line, evaluation only): PPO, FoRL RC, open-loop chunking at L = 2, 5, 10: r_env,
      waiting time [s], CO2 [kg]. Traffic envs are evaluated with ``reward_scale=1`` (the
      paper's reward units; training keeps the env default 0.01).
  5   highway discrete: the Table 1 rows; first measures highway's env steps/s on one core and
      prints it with the budget used.

Hyperparameters (κ, λ, α) per env are :data:`SETTINGS` (the paper's rule: the strongest
forecasting that keeps ≥ 90 % of PPO's r_env; these values come from the LunarLander frontier
runs in ``benchmarks/lunarlander_frontier.py`` and the paper's own ranges — re-choose them with
a sweep for a new budget). Override with ``--kappa``, ``--lam``, ``--alpha``.

Full mode (documented cost per run: see the report of the run; LunarLander at 1M steps is
about 40–60 min per run on one loaded core here)::

    python benchmarks/paper_tables.py --table 1 --env lunarlander_v0 --seeds 0 1 2 3 4 \\
        --timesteps 1000000 --episodes 20 --probe-size 100000 50000 50000 --jobs 2
    python benchmarks/paper_tables.py --table 1 --env intersection_v0 --seeds 0 1 2 --timesteps 200000
    python benchmarks/paper_tables.py --table 1 --env highway_v0 --seeds 0 1 2 --timesteps 2500000
    python benchmarks/paper_tables.py --table 3 --env lunarlander_v0 --seeds 0 1 2 --timesteps 1000000
    python benchmarks/paper_tables.py --table 4a --seeds 0 1 2 --timesteps 200000
    python benchmarks/paper_tables.py --table 5 --seeds 0 1 2     # budget from the measured speed

Smoke run (CI, ``tests/test_paper_tables.py``): ``python benchmarks/paper_tables.py --quick``
runs every table at a toy size (one seed, a few hundred steps, tiny probes) and checks that the
whole pipeline produces its files; its numbers mean nothing.

Outputs go to ``--out`` (default ``results/paper_tables``): ``runs/<env>/<method>_s<seed>_<config hash>/``
(one folder per training config, shared by the tables that train the same row),
``table<id>_<env>.md``, ``.csv``, ``_per_seed.csv`` and ``.png``.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import dataclasses
import hashlib
import json
import math
import multiprocessing as mp
import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from forl_ma.envs.spec import EnvSpec
from forl_ma.probes.loading import load_target
from forl_ma.probes.pipeline import probe_target
from forl_ma.probes.report import ProbeConfig, report_rows_flat
from forl_ma.probes.transformer import TransformerConfig
from forl_ma.runs.config import AlgoSpec, RunConfig
from forl_ma.runs.evaluation import evaluate_policy
from forl_ma.runs.run_folder import status
from forl_ma.runs.training import load_run, read_run_config, train
from forl_ma.sweeps.spec import trial_id
from forl_ma.utils import write_csv_atomic, write_json_atomic

HORIZONS = (2, 5, 10)
#: per-env κ (RC), λ (LC), α (TERL), κ_ex (ExFoRL's α) used by the table rows
SETTINGS: dict[str, dict[str, float]] = {
    "lunarlander_v0": {"kappa": 0.1, "lam": 0.5, "alpha": 0.05, "kappa_ex": 0.1},
    "intersection_v0": {"kappa": 0.02, "lam": 0.5, "alpha": 0.01, "kappa_ex": 0.02},
    "highway_v0": {"kappa": 0.05, "lam": 0.5, "alpha": 0.01, "kappa_ex": 0.05},
}
#: env options per table env (highway: continuous for Table 1, discrete for Table 5)
ENV_KWARGS: dict[str, dict[str, Any]] = {"highway_v0": {"continuous": True}}
PERTURBATION_SHARES = (0.0, 0.25, 0.5)


@dataclasses.dataclass(frozen=True)
class Row:
    """One table row: a label and what ``RunConfig.for_method`` needs."""

    label: str
    method: str
    forecast: dict = dataclasses.field(default_factory=dict)
    loss: dict = dataclasses.field(default_factory=dict)
    terl: dict | None = None


def table1_rows(s: dict[str, float]) -> list[Row]:
    """Table 1's rows with the env's settings ``s``."""
    k, lam = s["kappa"], s["lam"]
    return [
        Row("PPO", "ppo"),
        *(Row(f"FoRL L={L} RC", "rc", {"horizon": L, "kappa": k}) for L in HORIZONS),
        Row("FoRL L=10 LC", "lc", {"horizon": 10}, {"lam": lam}),
        Row("FoRL L=10 RC+LC", "rc+lc", {"horizon": 10, "kappa": k}, {"lam": lam}),
        Row("TERL", "terl", terl={"alpha": s["alpha"]}),
        Row("ExFoRL L=5", "exforl", {"horizon": 5, "kappa": s["kappa_ex"]}, {"lam": lam}),
    ]


def table3_rows(s: dict[str, float]) -> list[Row]:
    k, lam = s["kappa"], s["lam"]
    rows = []
    for L in HORIZONS:
        rows.append(Row(f"FoRL L={L}", "rc+lc", {"horizon": L, "kappa": k}, {"lam": lam}))
        rows.append(Row(f"FoRL_FAO L={L}", "fao", {"horizon": L, "kappa": k}, {"lam": lam}))
    return rows


def table4a_rows(s: dict[str, float]) -> list[Row]:
    rows = [Row("PPO", "ppo")]
    rows += [Row(f"FoRL L={L}", "rc", {"horizon": L, "kappa": s["kappa"]}) for L in HORIZONS]
    rows += [Row(f"AC L={L}", "chunking", {"horizon": L}) for L in HORIZONS]
    return rows


# ---------------------------------------------------------------------- one run
def run_row(job: dict) -> dict:
    """Train (or reuse), evaluate and probe one row for one seed; returns its result record."""
    row: Row = job["row"]
    run_dir = Path(job["run_dir"])
    config = row_config(job)
    t0 = time.time()
    finished = (
        (run_dir / "run.json").exists()
        and status(run_dir) == "finished"
        and read_run_config(run_dir).to_dict() == config.resolved().to_dict()  # the same run, not another budget
    )
    # one cache file per evaluation setting: Table 1 (probes) and 4a (perturbation) share runs
    settings_id = hashlib.sha256(json.dumps(_eval_settings(job), sort_keys=True).encode()).hexdigest()[:8]
    cached = run_dir / f"table_result_{settings_id}.json"
    if finished and cached.exists():  # evaluated and probed before with these settings: reuse
        previous = json.loads(cached.read_text())
        if previous.get("settings") == _eval_settings(job):
            return {**previous, "row": row.label}
    if not finished:
        train(config, run_dir, print_every_s=None, overwrite=True, progress_bar=False)
    train_s = time.time() - t0
    saved, model = load_run(run_dir)
    out: dict[str, Any] = {"row": row.label, "method": row.method, "seed": job["seed"], "train_s": round(train_s, 1)}
    shares = job.get("perturbation") or [None]
    unscaled = {"reward_scale": 1.0} if "reward_scale" in saved.env.kwargs else {}  # the paper's reward units
    for share in shares:
        eval_env = saved.env.replace(kwargs={**unscaled, **({} if share is None else {"perturbation_share": share})})
        res = evaluate_policy(model, eval_env, episodes=job["episodes"], seed=10_000)
        suffix = "" if share is None else f"@rho={share}"
        out[f"r_env{suffix}"] = res["r_env_mean"]
        for h, v in res.get("IF", {}).items():
            out[f"IF({h}){suffix}"] = v
        for h, v in res.get("ERR", {}).items():
            out[f"ERR({h}){suffix}"] = v
        if "episode_metrics" in res:
            per_ep = [next(iter(m.values())) for m in res["episode_metrics"]]
            for key in ("mean_waiting_time_s", "total_co2_kg"):
                values = [m[key] for m in per_ep if key in m]
                if values:
                    out[f"{key}{suffix}"] = float(np.mean(values))
    if job["probe"] and row.method != "chunking":
        n_train, n_val, n_test = job["probe_size"]
        tcfg = TransformerConfig(**job["transformer"])
        pcfg = ProbeConfig(horizons=HORIZONS, model=tcfg, q_samples=job["q_samples"])
        target = load_target(str(run_dir))
        try:
            report, _ = probe_target(target, pcfg, n_train, n_val, n_test, seed=job["seed"])
        finally:
            target.env.close()
        for rec in report_rows_flat(report):
            for key in ("SAP", "SAP_IS", "WMU"):
                out[f"{key}({rec['h']})"] = rec[key]
            out["Q"], out["C"] = rec["Q"], rec["C"]
    out["settings"] = _eval_settings(job)
    out["eval_s"] = round(time.time() - t0 - train_s, 1)
    write_json_atomic(cached, out, nan_as_null=True)
    shown = {k: round(v, 3) for k, v in out.items() if k in ("r_env", "IF(5)", "SAP(5)") and isinstance(v, float)}
    took = f"train {train_s:.0f} s, eval+probe {out['eval_s']:.0f} s"
    print(f"[{row.label} seed {job['seed']}] {took} {shown}", flush=True)
    return out


def row_config(job: dict) -> RunConfig:
    """The training run of one row and seed (what its run folder holds)."""
    row: Row = job["row"]
    env = EnvSpec(job["env"], kwargs=job["env_kwargs"])
    algo = AlgoSpec(seed=job["seed"], n_envs=job["n_envs"], kwargs=job["algo_kwargs"])
    fields: dict[str, Any] = {"algo": algo, "timesteps": job["timesteps"]}
    if row.terl is not None:
        fields["terl"] = row.terl
    return RunConfig.for_method(row.method, env, forecast=row.forecast or None, loss=row.loss or None, **fields)


def _eval_settings(job: dict) -> dict:
    """What a row's evaluation and probes depend on besides the trained run (JSON-able)."""
    keys = ("episodes", "probe", "probe_size", "transformer", "q_samples", "perturbation")
    return json.loads(json.dumps({k: job[k] for k in keys}))


# ---------------------------------------------------------------------- aggregation
def aggregate(results: list[dict], rows: list[Row]) -> list[dict]:
    """Mean and std over seeds of every numeric column, per row (in table order)."""
    table = []
    for row in rows:
        mine = [r for r in results if r["row"] == row.label]
        keys = [k for k in mine[0] if k not in ("row", "method", "seed", "settings")] if mine else []
        rec: dict[str, Any] = {"row": row.label, "seeds": len(mine)}
        for k in keys:
            vals = [r[k] for r in mine if isinstance(r.get(k), (int, float)) and not _nan(r.get(k))]
            if vals:
                rec[k] = float(np.mean(vals))
                rec[f"{k}_std"] = float(np.std(vals))
        table.append(rec)
    return table


def _nan(v: Any) -> bool:
    return v is None or (isinstance(v, float) and math.isnan(v))


def markdown(table: list[dict], columns: list[str], percent: set[str]) -> str:
    """A markdown table: ``mean ± std`` per column (percent columns ×100)."""
    head = "| row | seeds | " + " | ".join(columns) + " |"
    lines = [head, "|" + "---|" * (len(columns) + 2)]
    for rec in table:
        cells = []
        for c in columns:
            if c not in rec:
                cells.append("/")
                continue
            f = 100.0 if c in percent else 1.0
            cells.append(
                f"{f * rec[c]:.1f} ± {f * rec[c + '_std']:.1f}" if f == 100.0 else _num(rec[c], rec[c + "_std"])
            )
        lines.append(f"| {rec['row']} | {rec['seeds']} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _num(m: float, s: float) -> str:
    return f"{m:.1f} ± {s:.1f}" if abs(m) >= 10 else f"{m:.3f} ± {s:.3f}"


def plot(table: list[dict], columns: list[str], path: Path, title: str) -> None:
    """One bar chart per column with seed error bars (PNG)."""
    import matplotlib  # optional heavy dependency: only when a table is plotted

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols = [c for c in columns if any(c in r for r in table)]
    fig, axes = plt.subplots(1, max(len(cols), 1), figsize=(3.2 * max(len(cols), 1), 3.4), squeeze=False)
    labels = [r["row"] for r in table]
    for ax, c in zip(axes[0], cols):
        means = [r.get(c, np.nan) for r in table]
        stds = [r.get(f"{c}_std", 0.0) for r in table]
        ax.bar(range(len(labels)), means, yerr=stds, capsize=3, color="tab:blue")
        ax.set_xticks(range(len(labels)), labels, rotation=60, ha="right", fontsize=7)
        ax.set_title(c, fontsize=9)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    tmp = path.with_name(f".{path.name}.tmp.png")
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    os.replace(tmp, path)


# ---------------------------------------------------------------------- highway speed (Table 5)
def highway_steps_per_s(seconds: float = 10.0, continuous: bool = False) -> float:
    """Env steps per wall second of ``highway_v0`` with random actions, in this process (one core)."""
    from forl_ma.envs.registry import make_parallel_env

    env = make_parallel_env("highway_v0", continuous=continuous)
    try:
        env.reset(seed=0)
        steps, t0 = 0, time.time()
        while time.time() - t0 < seconds:
            if not env.agents:
                env.reset(seed=steps)
            env.step({a: env.action_space(a).sample() for a in env.agents})
            steps += 1
        return steps / (time.time() - t0)
    finally:
        env.close()


# ---------------------------------------------------------------------- main
def build_jobs(args, table: str, env: str, rows: list[Row]) -> list[dict]:
    base = ENV_KWARGS.get(env, {})
    if table == "5":
        base = {"continuous": False}
    env_kwargs = {**base, **args.env_kwargs}
    jobs = []
    for row in rows:
        for seed in args.seeds:
            steps = args.timesteps
            if row.method == "chunking":  # equal env steps: the learner counts chunks
                steps = max(1, steps // int(row.forecast["horizon"]))
            job = dict(
                row=row,
                env=env,
                env_kwargs=env_kwargs,
                seed=seed,
                n_envs=args.n_envs,
                algo_kwargs=args.algo_kwargs,
                timesteps=steps,
            )
            # a run folder per training config (not per table): tables with the same row share it
            run_id = trial_id(row_config(job), {})[:8]
            run_dir = Path(args.out) / "runs" / env / f"{_slug(row.method)}_s{seed}_{run_id}"
            jobs.append(
                dict(
                    **job,
                    run_dir=str(run_dir),
                    episodes=args.episodes,
                    probe=table != "4a",
                    probe_size=tuple(args.probe_size),
                    transformer=args.transformer,
                    q_samples=args.q_samples,
                    perturbation=list(PERTURBATION_SHARES) if table == "4a" else None,
                )
            )
    return jobs


def _slug(label: str) -> str:
    return "".join(ch if ch.isalnum() else "_" for ch in label).strip("_").lower()


def run_table(args, table: str, env: str) -> Path:
    settings = {
        **SETTINGS[env],
        **{k: v for k, v in (("kappa", args.kappa), ("lam", args.lam), ("alpha", args.alpha)) if v is not None},
    }
    rows = {"1": table1_rows, "3": table3_rows, "4a": table4a_rows, "5": table1_rows}[table](settings)
    if args.rows:
        rows = [r for r in rows if r.label in args.rows]
    jobs = build_jobs(args, table, env, rows)
    t0 = time.time()
    if args.jobs > 1:
        with concurrent.futures.ProcessPoolExecutor(args.jobs, mp_context=mp.get_context("forkserver")) as pool:
            results = list(pool.map(run_row, jobs))
    else:
        results = [run_row(j) for j in jobs]
    wall = time.time() - t0
    agg = aggregate(results, rows)
    if table == "4a":
        cols = [f"{k}@rho={s}" for s in PERTURBATION_SHARES for k in ("r_env", "mean_waiting_time_s", "total_co2_kg")]
        cols += [f"IF({h})@rho={s}" for s in PERTURBATION_SHARES for h in (2, 5)]
        percent = {c for c in cols if c.startswith("IF")}
    elif table == "3":
        cols = [f"IF({h})" for h in HORIZONS] + [f"SAP_IS({h})" for h in HORIZONS]
        percent = set(cols)
    else:
        metric = "ERR" if (env == "highway_v0" and table == "1") else "IF"
        cols = ["r_env"] + [f"{k}({h})" for k in (metric, "SAP", "SAP_IS", "WMU") for h in HORIZONS] + ["Q", "C"]
        percent = set() if metric == "ERR" else {c for c in cols if "(" in c}
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stem = out / f"table{table}_{env}"
    budget = f"{args.timesteps:,} env steps per run, seeds {list(args.seeds)}, {args.episodes} eval episodes"
    header = f"## Table {table} — {env} ({budget}; wall {wall:.0f} s)\n"
    if table == "5":
        header += f"highway_v0 (discrete) measured at {args.highway_speed:.1f} env steps/s on one core\n"
    text = header + "\n" + markdown(agg, cols, percent) + "\n"
    Path(f"{stem}.md").write_text(text)
    write_csv_atomic(Path(f"{stem}.csv"), agg)
    write_csv_atomic(Path(f"{stem}_per_seed.csv"), [{k: v for k, v in r.items() if k != "settings"} for r in results])
    plot(
        agg,
        ["r_env" if table != "4a" else "r_env@rho=0.0", cols[1 if table != "4a" else 3]],
        Path(f"{stem}.png"),
        header.strip(),
    )
    print(text, flush=True)
    return Path(f"{stem}.md")


QUICK = dict(
    timesteps=256,
    seeds=[0],
    episodes=1,
    n_envs=2,
    algo_kwargs={"n_steps": 128, "batch_size": 128, "n_epochs": 1},
    probe_size=[200, 100, 100],
    transformer={"emb_dim": 16, "nhead": 2, "num_layers": 1, "dim_feedforward": 32, "max_epochs": 1, "history": 4},
    q_samples=50,
)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--table", choices=("1", "3", "4a", "5"), default="1")
    p.add_argument("--env", default="lunarlander_v0", choices=sorted(SETTINGS))
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    p.add_argument("--timesteps", type=int, default=100_000)
    p.add_argument("--episodes", type=int, default=10)
    p.add_argument("--n-envs", type=int, default=None)
    p.add_argument("--algo-kwargs", type=json.loads, default={})
    p.add_argument("--env-kwargs", type=json.loads, default={})
    p.add_argument("--probe-size", type=int, nargs=3, default=[20_000, 5_000, 5_000], metavar=("TRAIN", "VAL", "TEST"))
    p.add_argument("--transformer", type=json.loads, default={}, help="TransformerConfig fields of the probes (JSON)")
    p.add_argument("--q-samples", type=int, default=2000)
    p.add_argument("--kappa", type=float, default=None)
    p.add_argument("--lam", type=float, default=None)
    p.add_argument("--alpha", type=float, default=None)
    p.add_argument("--rows", nargs="+", default=None, help="only these row labels")
    p.add_argument("--jobs", type=int, default=1, help="rows × seeds trained in parallel processes")
    p.add_argument("--out", default="results/paper_tables")
    p.add_argument("--quick", action="store_true", help="every table at a toy size (the CI smoke run)")
    args = p.parse_args(argv)
    if args.quick:
        for k, v in QUICK.items():
            setattr(args, k, v)
        args.highway_speed = highway_steps_per_s(2.0)
        plan = [
            ("1", "lunarlander_v0", ["PPO", "TERL", "ExFoRL L=5"]),
            ("3", "lunarlander_v0", ["FoRL L=2", "FoRL_FAO L=2"]),
            ("4a", "intersection_v0", ["PPO", "FoRL L=2", "AC L=2"]),
            ("5", "highway_v0", ["PPO"]),
        ]
        for table, env, rows in plan:
            args.rows = rows
            args.env_kwargs = {"episode_seconds": 60} if env == "intersection_v0" else {}
            args.timesteps = 64 if env == "highway_v0" else QUICK["timesteps"]
            highway = env == "highway_v0"  # a few env steps/s: the smallest sizes
            args.algo_kwargs = {"n_steps": 32, "batch_size": 32, "n_epochs": 1} if highway else QUICK["algo_kwargs"]
            args.probe_size = [60, 30, 30] if highway else QUICK["probe_size"]
            run_table(args, table, env)
        return 0
    if args.table == "5":
        args.env = "highway_v0"
        args.highway_speed = highway_steps_per_s(20.0)
        print(f"highway_v0 (discrete): {args.highway_speed:.1f} env steps/s on one core", flush=True)
    if args.table == "4a":
        args.env = "intersection_v0"
    run_table(args, args.table, args.env)
    return 0


if __name__ == "__main__":
    sys.exit(main())
