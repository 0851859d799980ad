"""The README's main job (``make demo`` → ``forl-ma demo``): GLOSA on the shipped intersection.

PPO and FoRL (RC+LC, L = 5) signal agents control ``intersection_v0``; the table compares
them with SUMO's fixed-time program, each without and with GLOSA vehicles (penetration 1,
range 250 m), plus the FoRL agent fine-tuned under GLOSA (paper section 5, Table 4's main
rows). Columns: mean waiting time per vehicle [s], total CO2 [kg], IF(L) [%], stops per
vehicle, travel time [s], mean ± std over ``--episodes`` seeded 1200 s episodes.

By default the agents are the checkpoints shipped in ``forl_ma/checkpoints/intersection_v0``,
made by the project's own commands (each folder's ``run.json`` records its command; all of
them are in ``COMMANDS.sh`` there; their weights are read from safetensors, never unpickled).
``--train`` makes fresh ones under ``--out``/runs (a finished run there is reused, an
unfinished one of the same settings resumed; nothing is deleted) with the same settings
(about 10 minutes on 2 idle cores). Writes ``table.csv``, ``episodes.csv``, ``summary.json``
and ``time_space.png`` (vehicle trajectories at the light, Figure 5 style) under ``--out``.

Deterministic: SUMO with a fixed seed and deterministic policy actions give the same table on
every run; ``--train`` reproduces the shipped checkpoints only up to torch's CPU floating
point (same machine kind and thread count: identical).
"""

from __future__ import annotations

import json
import time
from pathlib import Path

from forl_ma.envs.spec import EnvSpec
from forl_ma.experiments.glosa_table import (
    GLOSA_DEFAULTS,
    LABELS,
    TRAIN_ALGO_KWARGS,
    evaluate_row,
    format_table,
    plot_rows,
    summarise,
)
from forl_ma.forl.spec import ForecastSpec
from forl_ma.runs.config import AlgoSpec, RunConfig
from forl_ma.runs.run_folder import status
from forl_ma.runs.training import finetune, load_run, train
from forl_ma.utils import write_csv_atomic, write_json_atomic

#: shipped checkpoints (made by ``COMMANDS.sh`` in the same folder)
CHECKPOINTS = Path(__file__).resolve().parents[1] / "checkpoints" / "intersection_v0"
#: the settings of the shipped checkpoints (and of ``benchmarks/glosa.py``'s seed-0 runs)
DEMO_TIMESTEPS = 50_000
DEMO_FT_TIMESTEPS = 20_000
EPISODE_SECONDS = 1200
#: table row → checkpoint it runs (None: SUMO's fixed-time program)
ROWS = {
    "fixed": None,
    "fixed_glosa": None,
    "ppo": "ppo",
    "ppo_glosa": "ppo",
    "forl5": "forl5",
    "forl5_glosa": "forl5",
    "forl5_glosa_ft": "forl5_glosa_ft",
}
PLOT_WINDOW = (300.0, 600.0)


def train_checkpoints(out: Path, timesteps: int, ft_timesteps: int) -> Path:
    """Train ``ppo`` and ``forl5`` and fine-tune ``forl5`` under GLOSA into ``out``; the same
    calls as ``COMMANDS.sh``'s ``forl-ma train`` / ``forl-ma finetune``."""
    env = EnvSpec("intersection_v0", kwargs=dict(episode_seconds=EPISODE_SECONDS, reward_scale=0.01))
    algo = AlgoSpec(seed=0, kwargs=TRAIN_ALGO_KWARGS)
    configs = {  # FoRL: RC+LC with the specs' defaults L = 5, κ = 0.1, β = 1, λ = 0.5
        "ppo": RunConfig.for_method("ppo", env, timesteps=timesteps, algo=algo),
        "forl5": RunConfig.for_method("rc+lc", env, forecast=ForecastSpec(horizon=5), timesteps=timesteps, algo=algo),
    }
    for name, cfg in configs.items():
        if _finished(out / name):
            print(f"== reusing the finished run {out / name}", flush=True)
            continue
        print(f"== training {name} on intersection_v0 for {timesteps:,} steps", flush=True)
        train(cfg, out / name, print_every_s=15)  # resumes an unfinished run of this config; refuses other folders
    if _finished(out / "forl5_glosa_ft"):
        print(f"== reusing the finished run {out / 'forl5_glosa_ft'}", flush=True)
    else:
        print(f"== fine-tuning forl5 under GLOSA for {ft_timesteps:,} steps", flush=True)
        finetune(out / "forl5", out / "forl5_glosa_ft", ft_timesteps, glosa=dict(GLOSA_DEFAULTS), print_every_s=15)
    return out


def row_settings(config: RunConfig | None) -> dict:
    """What :func:`evaluate_row` needs of a row's trained run (None: the fixed-time rows):
    the FoRL reward's κ and β (for IF bookkeeping) and the training seed."""
    forl = config is not None and config.forl
    return {
        "kappa": config.forecast.kappa if forl else 0.0,
        "beta": config.forecast.beta if forl else 1.0,
        "train_seed": config.algo.seed if config is not None else None,
    }


def _finished(run_dir: Path) -> bool:
    """A finished run folder (then ``--train`` reuses it; it never deletes anything)."""
    return (run_dir / "run.json").exists() and status(run_dir) == "finished"


def run_demo(args) -> int:
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.train:
        source = train_checkpoints(
            out / "runs", args.timesteps or DEMO_TIMESTEPS, args.ft_timesteps or DEMO_FT_TIMESTEPS
        )
    else:
        source = Path(args.checkpoints) if args.checkpoints else CHECKPOINTS
        missing = [n for n in set(ROWS.values()) - {None} if not (source / n / "config.json").exists()]
        if missing:
            raise SystemExit(
                f"forl-ma demo: no checkpoint {', '.join(sorted(missing))} under {source}; "
                "run `forl-ma demo --train` to make them"
            )
        print(f"== using the checkpoints in {source} (made by the commands in their run.json; --train makes new ones)")
    trust = bool(getattr(args, "trust_pickle", False))
    models = {name: load_run(source / name, trust_pickle=trust) for name in sorted(set(ROWS.values()) - {None})}
    glosa = dict(GLOSA_DEFAULTS)
    episodes, recorders = [], {}
    t_start = time.time()
    for row, name in ROWS.items():
        config, model = models[name] if name else (None, None)
        t0 = time.time()
        eps, rec = evaluate_row(
            row,
            model,
            glosa,
            episodes=args.episodes,
            eval_seed=1000,
            episode_seconds=EPISODE_SECONDS,
            record=row.startswith("forl5"),
            **row_settings(config),
        )
        episodes.extend(eps)
        if rec is not None:
            recorders[LABELS[row]] = rec
        wait = sum(e["mean_waiting_time_s"] for e in eps) / len(eps)
        print(
            f"   {LABELS[row]:<28} {len(eps)} episodes in {time.time() - t0:5.1f} s  (waiting {wait:.1f} s)", flush=True
        )
    table = summarise(episodes, list(ROWS))
    text = format_table(table)
    print("\n" + text)
    plot = plot_rows(recorders, str(out / "time_space.png"), PLOT_WINDOW)
    write_csv_atomic(out / "episodes.csv", episodes)
    write_csv_atomic(out / "table.csv", table)
    write_json_atomic(
        out / "summary.json",
        {
            "table": table,
            "table_text": text,
            "checkpoints": str(source),
            "episodes": args.episodes,
            "eval_seeds": [1000 + i for i in range(args.episodes)],
            "episode_seconds": EPISODE_SECONDS,
            "glosa": glosa,
            "runs": {n: {"command": _command(source / n)} for n in models},
            "eval_wall_s": round(time.time() - t_start, 1),
        },
    )
    print(f"\nwritten to {out}/: table.csv, episodes.csv, summary.json, {Path(plot).name}")
    return 0


def _command(run_dir: Path) -> list[str] | None:
    """The command recorded in a run folder's ``run.json`` (None when absent)."""
    path = run_dir / "run.json"
    return json.loads(path.read_text()).get("command") if path.exists() else None
