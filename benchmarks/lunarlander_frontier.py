"""Return–forecastability frontier on LunarLander (paper Figure 1 / Table 1, reduced scale).

Trains plain PPO and FoRL (RC+LC, L=5) at a few κ/λ settings for the same budget and seed,
evaluates each over deterministic episodes, and prints r_env, IF(2), IF(5) per run plus the
share of PPO's r_env each FoRL run keeps. Runs go in parallel worker processes (``--jobs``).

    python benchmarks/lunarlander_frontier.py --timesteps 1000000 --jobs 2

The setting that meets the issue's bar (≥ 90 % of PPO's r_env with IF(5) ≥ 60 %) raises κ in
stages of 1M steps, each stage continuing the previous one's model (``--extend``; PPO gets the
same budget). Run the stages in order, each after the one before has finished::

    python benchmarks/lunarlander_frontier.py --only ppo forl_rc+lc_k0.1_l1_ent0
    python benchmarks/lunarlander_frontier.py --only ppo_x2 forl_rc+lc_k0.1to0.2_l1_ent0_x2 --extend 1000000
    python benchmarks/lunarlander_frontier.py --only ppo_x3 forl_rc+lc_k0.1to0.2to0.4_l1_ent0_x3 --extend 1000000
    python benchmarks/lunarlander_frontier.py --only ppo_x4 forl_rc+lc_k0.1to0.2to0.4to0.8_l1_ent0_x4 \
        forl_rc+lc_k0.1to0.2to0.4_l1to3_ent0_x4 --extend 1000000 --jobs 3

(measured: 4M steps each, seed 0: PPO 275.3; κ → 0.8 r_env 265.7 (96.5 %), IF(5) 68.8 %;
κ 0.4 with λ → 3 r_env 282.6 (102.6 %), IF(5) 62.2 %). Each stage is 6–20 min per run on this
machine depending on load.

Writes ``results/lunarlander_frontier/{frontier.csv,frontier.json,frontier.png}`` and one run
folder per setting (model, config, metrics). An existing finished run folder is reused, so an
interrupted sweep resumes where it stopped.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import sys
import time
from pathlib import Path

from forl_ma.envs.spec import EnvSpec
from forl_ma.runs.config import AlgoSpec, RunConfig
from forl_ma.runs.evaluation import evaluate_policy
from forl_ma.runs.training import finetune, load_run, train
from forl_ma.utils import write_csv_atomic, write_figure_atomic, write_json_atomic

#: (name, method, kappa, lam): the paper sweeps κ for RC and λ for LC; RC+LC combines them.
#: A fifth element, when present, holds further loss-spec fields (``_ent0``: the entropy
#: bonus on the executed head only, ``entropy_heads="executed"``).
SETTINGS = [
    ("ppo", "ppo", 0.0, 0.0),
    ("forl_rc+lc_k0.02_l0.5", "rc+lc", 0.02, 0.5),
    ("forl_rc+lc_k0.05_l0.5", "rc+lc", 0.05, 0.5),
    ("forl_rc+lc_k0.1_l0.5", "rc+lc", 0.1, 0.5),
    ("forl_rc+lc_k0.2_l0.5", "rc+lc", 0.2, 0.5),
    ("forl_rc_k0.05", "rc", 0.05, 0.0),
    ("forl_rc+lc_k0.05_l0.5_ent0", "rc+lc", 0.05, 0.5, {"entropy_heads": "executed"}),
    ("forl_rc+lc_k0.1_l1_ent0", "rc+lc", 0.1, 1.0, {"entropy_heads": "executed"}),
    ("forl_rc+lc_k0.2_l1_ent0", "rc+lc", 0.2, 1.0, {"entropy_heads": "executed"}),
]


#: Second stage (``--extend STEPS``): continue finished runs for STEPS more steps, so every
#: agent gets the same doubled budget; (name, first-stage run, overrides of the FoRL weights).
EXTENSIONS = [
    ("ppo_x2", "ppo", {}),
    ("forl_rc+lc_k0.05_l0.5_x2", "forl_rc+lc_k0.05_l0.5", {}),
    ("forl_rc+lc_k0.05to0.2_l0.5_x2", "forl_rc+lc_k0.05_l0.5", {"kappa": 0.2}),
    ("forl_rc+lc_k0.1to0.2_l1_ent0_x2", "forl_rc+lc_k0.1_l1_ent0", {"kappa": 0.2}),
    # third stage (run with --extend after the second): 3M steps each
    ("ppo_x3", "ppo_x2", {}),
    ("forl_rc+lc_k0.1to0.2to0.4_l1_ent0_x3", "forl_rc+lc_k0.1to0.2_l1_ent0_x2", {"kappa": 0.4}),
    # fourth stage: 4M steps each
    ("ppo_x4", "ppo_x3", {}),
    ("forl_rc+lc_k0.1to0.2to0.4to0.8_l1_ent0_x4", "forl_rc+lc_k0.1to0.2to0.4_l1_ent0_x3", {"kappa": 0.8}),
    ("forl_rc+lc_k0.1to0.2to0.4_l1to3_ent0_x4", "forl_rc+lc_k0.1to0.2to0.4_l1_ent0_x3", {"lam": 3.0}),
]


def _finished(run_dir: Path) -> bool:
    return (run_dir / "model.zip").exists() and json.loads((run_dir / "run.json").read_text()).get(
        "status"
    ) == "completed"


def run_one(args: tuple) -> dict:
    name, method, kappa, lam, extra, timesteps, seed, out, episodes = args
    run_dir = Path(out) / name
    if isinstance(method, tuple):  # an extension: ("extend", base run name, overrides)
        _, base, overrides = method
        if not _finished(run_dir):
            if (run_dir / "model.zip").exists():
                (run_dir / "model.zip").unlink()
            print(
                f"[{name}] continuing {base} for {timesteps:,} steps with {overrides or 'the same settings'}",
                flush=True,
            )
            finetune(Path(out) / base, run_dir, timesteps, overrides=overrides, progress_bar=False, print_every_s=60)
    elif not _finished(run_dir):
        if (run_dir / "model.zip").exists():
            (run_dir / "model.zip").unlink()
        forl = method != "ppo"
        cfg = RunConfig.for_method(
            method,
            EnvSpec("lunarlander_v0"),
            forecast=dict(horizon=5, kappa=kappa, beta=1.0) if forl else None,
            loss=dict(lam=lam, **extra) if forl else None,
            timesteps=timesteps,
            algo=AlgoSpec(seed=seed),
        )
        print(f"[{name}] training {timesteps:,} steps", flush=True)
        train(cfg, run_dir, progress_bar=False, print_every_s=60)
    config, model = load_run(run_dir)
    method = config.method
    result = evaluate_policy(model, config.env, episodes=episodes, deterministic=True, seed=10_000 + seed)
    run_info = json.loads((run_dir / "run.json").read_text())
    row = {
        "name": name,
        "method": method,
        "kappa": config.kappa,
        "lam": config.lam,
        "entropy_heads": config.entropy_heads,
        "horizon": config.horizon if config.forl else None,
        "timesteps": run_info.get("timesteps"),
        "init_from": config.init_from,
        "train_steps_per_s": run_info.get("steps_per_s"),
        "seed": seed,
        "episodes": episodes,
        "r_env": result["r_env_mean"],
        "r_env_std": result["r_env_std"],
        "IF_2": result.get("IF", {}).get(2),
        "IF_5": result.get("IF", {}).get(5),
    }
    write_json_atomic(run_dir / "eval.json", result)
    print(f"[{name}] r_env {row['r_env']:.1f}  IF(5) {row['IF_5']}", flush=True)
    return row


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--timesteps", type=int, default=1_000_000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--episodes", type=int, default=20)
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--out", default="results/lunarlander_frontier")
    p.add_argument("--only", nargs="*", help="names of settings to run (default all)")
    p.add_argument(
        "--extend",
        type=int,
        default=0,
        metavar="STEPS",
        help="also continue the EXTENSIONS' first-stage runs for STEPS more steps each",
    )
    a = p.parse_args(argv)
    settings = [s for s in SETTINGS if not a.only or s[0] in a.only]
    jobs = [
        (n, m, k, lam, (extra or [{}])[0], a.timesteps, a.seed, a.out, a.episodes) for n, m, k, lam, *extra in settings
    ]
    if a.extend:
        jobs += [
            (n, ("extend", base, ov), None, None, {}, a.extend, a.seed, a.out, a.episodes)
            for n, base, ov in EXTENSIONS
            if not a.only or n in a.only
        ]
    t0 = time.time()
    with mp.get_context("forkserver").Pool(a.jobs) as pool:
        rows = pool.map(run_one, jobs, chunksize=1)
    out = Path(a.out)
    rows = merge_rows(out / "frontier.json", rows)
    for r in rows:  # compare with the PPO run of the same budget
        ppo = next((p for p in rows if p["method"] == "ppo" and p["timesteps"] == r["timesteps"]), None)
        r["r_env_share_of_ppo"] = (r["r_env"] / ppo["r_env"]) if ppo and ppo["r_env"] > 0 else None
    write_csv_atomic(out / "frontier.csv", rows)
    write_json_atomic(out / "frontier.json", {"rows": rows, "wall_s": time.time() - t0, "argv": sys.argv})
    print_table(rows)
    plot(rows, out / "frontier.png")
    ok = [r for r in rows if r["method"] != "ppo" and (r["r_env_share_of_ppo"] or 0) >= 0.9 and (r["IF_5"] or 0) >= 0.6]
    print(f"\nFoRL settings keeping ≥90% of PPO's r_env with IF(5) ≥ 60%: {[r['name'] for r in ok] or 'none'}")
    return 0


def merge_rows(previous: Path, rows: list[dict]) -> list[dict]:
    """This invocation's rows, after the earlier invocations' rows of other settings (so a sweep
    run in parts ends with one table)."""
    new = {r["name"] for r in rows}
    old = json.loads(previous.read_text())["rows"] if previous.exists() else []
    return [r for r in old if r["name"] not in new] + rows


def print_table(rows: list[dict]) -> None:
    fmt = "{:<30} {:>9} {:>6} {:>5} {:>9} {:>7} {:>7} {:>7} {:>6}"
    print(fmt.format("run", "steps", "kappa", "lam", "r_env", "±std", "IF(2)%", "IF(5)%", "%PPO"))
    for r in rows:
        pct = lambda v: "-" if v is None else f"{100 * v:.1f}"
        print(
            fmt.format(
                r["name"],
                f"{r['timesteps']:,}",
                r["kappa"],
                r["lam"],
                f"{r['r_env']:.1f}",
                f"{r['r_env_std']:.1f}",
                pct(r["IF_2"]),
                pct(r["IF_5"]),
                pct(r["r_env_share_of_ppo"]),
            )
        )


def plot(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for r in rows:
        x = 0.0 if r["IF_5"] is None else 100 * r["IF_5"]
        ax.errorbar(x, r["r_env"], yerr=r["r_env_std"], fmt="o", capsize=3, label=r["name"])
    ax.set_xlabel("IF(5) [%]")
    ax.set_ylabel("r_env (mean ± std over evaluation episodes)")
    ax.set_title("LunarLander: return vs internal forecast accuracy")
    ax.legend(fontsize=7)
    fig.tight_layout()
    write_figure_atomic(fig, path, dpi=120)


if __name__ == "__main__":
    raise SystemExit(main())
