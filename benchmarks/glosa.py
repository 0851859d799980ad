"""Table 4 of the paper at reduced scale on ``intersection_v0``: PPO and FoRL signals with and
without GLOSA, fine-tuned under GLOSA (FT), and the fixed-time light with no GLOSA, our GLOSA
and SUMO's own ``device.glosa``.

Rows (``--rows`` picks a subset):

=========================  ==========================================================
``ppo``                    PPO (method ``ppo``), no GLOSA
``ppo_glosa``              the same model, GLOSA on (the light announces its action: 3 s)
``ppo_glosa_ft``           PPO fine-tuned ``--ft-timesteps`` with GLOSA on
``forl5``                  FoRL (RC+LC) L=5, no GLOSA (IF(5) reported)
``forl5_glosa``            the same model, GLOSA on (15 s of forecast)
``forl5_glosa_ft``         FoRL L=5 fine-tuned with GLOSA on
``forl2_glosa_ft``         FoRL L=2, trained then fine-tuned with GLOSA on
``forl10_glosa_ft``        FoRL L=10, trained then fine-tuned with GLOSA on
``forl10_glosa_ft_conf``   the L=10 fine-tuned model, forecast steps delivered only up to the
                           first one the policy gives probability < ``--tau`` (the paper's
                           suggested remedy for wrong long-horizon advice)
``fixed``                  the network's fixed-time program run by SUMO (``sumo_programs=static``)
``fixed_glosa``            + our GLOSA (receivers read SUMO's static plan)
``fixed_sumo_glosa``       + SUMO's ``device.glosa`` (probability 1, same range / min speed)
``planL_glosa`` (L=1,2,5,10)  the fixed-time plan driven by ``FixedTimeController``
                           and announced L decisions ahead through the FoRL wrapper
                           (perfect forecasts, IF = 100 %) + GLOSA: the forecast-horizon
                           effect without learning
=========================  ==========================================================

Columns: mean waiting time per vehicle [s], total CO2 [kg] (SUMO's emissions device, HBEFA),
IF(L) [%] (share of decisions whose L announced actions were all executed), stops per
vehicle, mean travel time [s] (GLOSA trades waiting for slower driving), each the mean
(± std) over training seeds × evaluation episodes (rows without training: evaluation episodes
only). GLOSA: penetration 1, range 250 m, v_min 5 m/s, a_max 2 m/s², T_act 60 s, no latency
(``--glosa`` JSON overrides).

Training uses the team's trainer (``RunConfig`` / ``train``; 2 worker processes, one SUMO
each); episodes are shortened to ``--episode-seconds`` (default 1200 s of the paper's demand
profile) and rewards scaled by 0.01. Trained runs are cached under ``--out``/runs and
reused when present. Fine-tuning is ``forl_ma.runs.training.finetune`` (what ``forl-ma
finetune RUN --env-kwargs '{"glosa": {...}}'`` runs). The rows themselves are
:mod:`forl_ma.experiments.glosa_table` (shared with ``forl-ma demo``).

Full run, as measured for the issue note (2 training seeds × 8 trainings of 50k / 20k steps
= 560k steps, 16 rows × 4 evaluation episodes of 1200 s): 70 min on the 2-core machine while
two LunarLander trainings shared it (load 4–6); PPO reaches its plateau by ~50k steps here::

    python benchmarks/glosa.py --timesteps 50000 --ft-timesteps 20000 --seeds 0,1 --eval-episodes 4

One seed (``--seeds 0``) takes about half as long.

Smoke run (a few minutes)::

    python benchmarks/glosa.py --smoke

Writes ``table.csv``, ``episodes.csv``, ``results.json``, ``time_space_forl5.png`` and
``time_space_fixed.png`` under ``--out`` (default ``results/glosa``), atomically.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from forl_ma.envs.spec import EnvSpec
from forl_ma.experiments.glosa_table import (
    GLOSA_DEFAULTS,
    HORIZON,
    LABELS,
    TRAIN_ALGO_KWARGS,
    evaluate_row,
    format_table,
    plot_rows,
    row_spec,
    summarise,
)
from forl_ma.forl.spec import ForecastSpec, LossConditioningSpec
from forl_ma.runs.config import AlgoSpec, RunConfig
from forl_ma.utils import write_csv_atomic, write_json_atomic

ROWS = (
    "ppo",
    "ppo_glosa",
    "ppo_glosa_ft",
    "forl5",
    "forl5_glosa",
    "forl5_glosa_ft",
    "forl2_glosa_ft",
    "forl10_glosa_ft",
    "forl10_glosa_ft_conf",
    "fixed",
    "fixed_glosa",
    "fixed_sumo_glosa",
    "plan1_glosa",
    "plan2_glosa",
    "plan5_glosa",
    "plan10_glosa",
)


# ---------------------------------------------------------------- training
def train_kwargs(a) -> dict:
    return dict(episode_seconds=a.episode_seconds, reward_scale=0.01)


def algo_kwargs(a) -> dict:
    return {**TRAIN_ALGO_KWARGS, "n_steps": a.n_steps}


def base_config(name: str, seed: int, a) -> RunConfig:
    forl = name != "ppo"
    return RunConfig.for_method(
        "rc+lc" if forl else "ppo",
        EnvSpec("intersection_v0", kwargs=train_kwargs(a)),
        forecast=ForecastSpec(horizon=HORIZON[name], kappa=a.kappa, beta=a.beta) if forl else None,
        loss=LossConditioningSpec(lam=a.lam) if forl else None,
        timesteps=a.timesteps,
        algo=AlgoSpec(seed=seed, n_envs=a.n_envs, subprocess=True, kwargs=algo_kwargs(a)),
    )


def get_base(name: str, seed: int, a, log):
    from forl_ma.runs.training import load_run, train

    run_dir = Path(a.out) / "runs" / f"{name}_s{seed}"
    if not (run_dir / "model.zip").exists():
        t0 = time.time()
        train(base_config(name, seed, a), run_dir, progress_bar=False, print_every_s=60.0)
        log(f"trained {name} seed {seed} in {time.time() - t0:.0f} s")
    return load_run(run_dir)


def get_finetuned(name: str, seed: int, a, glosa: dict, log):
    """The base run fine-tuned ``--ft-timesteps`` under GLOSA, as ``forl-ma finetune RUN
    --glosa '{...}'`` runs it."""
    from forl_ma.runs.training import finetune, load_run

    ft_dir = Path(a.out) / "runs" / f"{name}_glosa_ft_s{seed}"
    if (ft_dir / "model.zip").exists():
        return load_run(ft_dir)
    get_base(name, seed, a, log)
    t0 = time.time()
    finetune(
        Path(a.out) / "runs" / f"{name}_s{seed}",
        ft_dir,
        a.ft_timesteps,
        glosa=glosa,
        progress_bar=False,
        print_every_s=60.0,
    )
    log(f"fine-tuned {name} seed {seed} under GLOSA in {time.time() - t0:.0f} s")
    return load_run(ft_dir)


# ---------------------------------------------------------------- table
def checks(table: list[dict]) -> dict:
    """The issue's "Done when" comparisons that the rows present allow."""
    by = {t["row"]: t for t in table}
    out: dict = {}
    if {"fixed", "fixed_glosa"} <= set(by):
        f, g = by["fixed"], by["fixed_glosa"]
        out["fixed_glosa_fewer_stops"] = g["stops_per_vehicle"] < f["stops_per_vehicle"]
        out["fixed_glosa_less_co2"] = g["total_co2_kg"] < f["total_co2_kg"]
    if {"fixed_glosa", "fixed_sumo_glosa"} <= set(by):
        g, s = by["fixed_glosa"]["mean_waiting_time_s"], by["fixed_sumo_glosa"]["mean_waiting_time_s"]
        out["fixed_glosa_vs_sumo_waiting_rel"] = (g - s) / s if s else float("nan")
        out["fixed_glosa_within_10pct_of_sumo_or_better"] = g <= 1.1 * s
    if {"forl5_glosa_ft", "ppo"} <= set(by):
        out["forl5_glosa_ft_beats_ppo_waiting"] = (
            by["forl5_glosa_ft"]["mean_waiting_time_s"] < by["ppo"]["mean_waiting_time_s"]
        )
    if {"ppo", "ppo_glosa"} <= set(by):
        out["ppo_glosa_minus_ppo_waiting_s"] = by["ppo_glosa"]["mean_waiting_time_s"] - by["ppo"]["mean_waiting_time_s"]
    for other in ("forl2_glosa_ft", "forl10_glosa_ft", "forl10_glosa_ft_conf"):
        if {other, "forl5_glosa_ft"} <= set(by):
            out[f"{other}_minus_forl5_ft_waiting_s"] = (
                by[other]["mean_waiting_time_s"] - by["forl5_glosa_ft"]["mean_waiting_time_s"]
            )
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--rows", default=",".join(ROWS), help="comma-separated subset of: " + ", ".join(ROWS))
    p.add_argument("--timesteps", type=int, default=50000, help="training steps per base model")
    p.add_argument("--ft-timesteps", type=int, default=20000, help="fine-tuning steps under GLOSA")
    p.add_argument("--seeds", default="0,1", help="training seeds, comma-separated")
    p.add_argument("--eval-episodes", type=int, default=4)
    p.add_argument("--eval-seed", type=int, default=1000, help="env seed of the first evaluation episode")
    p.add_argument("--episode-seconds", type=int, default=1200)
    p.add_argument("--n-envs", type=int, default=2)
    p.add_argument("--n-steps", type=int, default=TRAIN_ALGO_KWARGS["n_steps"], help="PPO rollout steps per env copy")
    p.add_argument("--kappa", type=float, default=ForecastSpec.kappa, help="RC weight κ (eq. 8)")
    p.add_argument("--lam", type=float, default=LossConditioningSpec.lam, help="LC weight λ (eq. 10)")
    p.add_argument("--beta", type=float, default=ForecastSpec.beta, help="decay β (eq. 8-10)")
    p.add_argument("--glosa", default="{}", help="JSON overrides of the GLOSA config")
    p.add_argument("--tau", type=float, default=0.6, help="confidence threshold of the *_conf row")
    p.add_argument("--plot-window", default="300,600", help="time window [s] of the time-space plots")
    p.add_argument("--out", default="results/glosa")
    p.add_argument("--smoke", action="store_true", help="tiny budgets: proves the pipeline, numbers meaningless")
    a = p.parse_args(argv)
    if a.smoke:
        a.timesteps, a.ft_timesteps, a.eval_episodes, a.episode_seconds, a.n_steps = 256, 128, 1, 180, 64
        a.seeds = "0"
        a.plot_window = "0,180"
        if a.out == "results/glosa":
            a.out = "results/glosa_smoke"
    rows = [r.strip() for r in a.rows.split(",") if r.strip()]
    bad = [r for r in rows if r not in ROWS]
    if bad:
        p.error(f"unknown rows {bad}; known: {', '.join(ROWS)}")
    seeds = [int(s) for s in a.seeds.split(",")]
    glosa = {**GLOSA_DEFAULTS, **json.loads(a.glosa)}
    from forl_ma.glosa import GlosaConfig

    GlosaConfig.coerce(glosa)  # validate early
    window = tuple(float(x) for x in a.plot_window.split(","))
    import torch as th

    th.set_num_threads(1)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    t_start = time.time()
    log_lines: list[str] = []

    def log(msg: str) -> None:
        line = f"[{time.time() - t_start:7.1f} s] {msg}"
        log_lines.append(line)
        print(line, flush=True)

    episodes: list[dict] = []
    recorders: dict[str, dict] = {"forl5": {}, "fixed": {}}
    for seed in seeds:
        for row in rows:
            base, glosa_on, ft = row_spec(row)
            if (base is None or base.startswith("plan")) and seed != seeds[0]:
                continue  # nothing trained: the same episodes for every seed
            model = None
            if base is not None and not base.startswith("plan"):
                _, model = get_finetuned(base, seed, a, glosa, log) if ft else get_base(base, seed, a, log)
            plot = seed == seeds[0] and row in (
                "forl5",
                "forl5_glosa",
                "forl5_glosa_ft",
                "fixed",
                "fixed_glosa",
                "fixed_sumo_glosa",
            )
            t0 = time.time()
            eps, rec = evaluate_row(
                row,
                model,
                glosa,
                episodes=a.eval_episodes,
                eval_seed=a.eval_seed,
                episode_seconds=a.episode_seconds,
                kappa=a.kappa,
                beta=a.beta,
                tau=a.tau,
                train_seed=seed,
                record=plot,
            )
            episodes.extend(eps)
            if rec is not None:
                recorders["forl5" if row.startswith("forl5") else "fixed"][LABELS[row]] = rec
            log(
                f"evaluated {row} seed {seed}: {len(eps)} episodes in {time.time() - t0:.0f} s, "
                f"waiting {np.mean([e['mean_waiting_time_s'] for e in eps]):.1f} s"
            )
    table = summarise(episodes, rows)
    print()
    text = format_table(table)
    print(text, flush=True)
    result_checks = checks(table)
    print("\nchecks:", json.dumps(result_checks, indent=1))
    plots = []
    for key, recs in recorders.items():
        if recs:
            plots.append(plot_rows(recs, str(out / f"time_space_{key}.png"), window))
    write_csv_atomic(out / "episodes.csv", episodes)
    write_csv_atomic(out / "table.csv", table)
    write_json_atomic(
        out / "results.json",
        {
            "table": table,
            "checks": result_checks,
            "table_text": text,
            "episodes": episodes,
            "budgets": {
                "timesteps": a.timesteps,
                "ft_timesteps": a.ft_timesteps,
                "seeds": seeds,
                "eval_episodes": a.eval_episodes,
                "eval_seed": a.eval_seed,
                "episode_seconds": a.episode_seconds,
                "n_envs": a.n_envs,
                "n_steps": a.n_steps,
                "kappa": a.kappa,
                "lam": a.lam,
                "beta": a.beta,
            },
            "glosa": glosa,
            "plots": plots,
            "wall_s": round(time.time() - t_start, 1),
            "log": log_lines,
            "argv": sys.argv,
            "cpu_count": os.cpu_count(),
            "load_avg_at_end": os.getloadavg(),
            "smoke": a.smoke,
        },
    )
    log(f"wrote {out}/table.csv, episodes.csv, results.json, {', '.join(Path(x).name for x in plots)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
