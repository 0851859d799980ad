"""Forecastability probes at reduced scale (paper Table 1 columns IF / SAP / SAP_IS / WMU, Q, C).

LunarLander suite: probes a PPO run and a FoRL run (L = 5) at h = 2, 5, 10 and checks the
paper's central claim, SAP(5) of FoRL > SAP(5) of PPO (paper, 5M steps: 49 % vs 85 %).
TSC suite: the fixed-time and max-pressure controllers on ``intersection_v0`` (a fixed plan
should give SAP(10) ≥ 95 %; max-pressure reacts to traffic and should be harder).

    python benchmarks/probes.py                         # LunarLander, runs found under results/
    python benchmarks/probes.py --runs ppo=results/lunarlander_frontier/ppo \\
                                      forl=results/lunarlander_frontier/forl_rc_k0.1
    python benchmarks/probes.py --suite tsc
    python benchmarks/probes.py --suite all --train 100000 --val 50000 --test 50000 --epochs 30

Run discovery (no ``--runs``): ``results/lunarlander_frontier/ppo`` and, among the finished
FoRL run folders there with horizon 5, the one with the largest κ whose evaluated r_env
(``eval.json``) keeps ≥ 90 % of PPO's (the paper's Table 1 rule); without evaluations, the
largest κ. Nothing is trained unless ``--train-missing STEPS`` is given.

Last measured (2-core CPU shared with training; 1M-step runs of benchmarks/lunarlander_frontier.py;
20k/5k/5k transitions; paper Transformer, max 8 epochs, patience 2 -- SAP was still improving at
epoch 8, so absolute values are below a full-budget run; % of test steps)::

    run                      h   IF    SAP  SAP_IS  WMU    Q      C    r_env (20 ep.)
    ppo                      2   /    67.5  69.6   76.5   0.528  1.483  259
                             5   /    23.2  23.2   26.1
                            10   /    11.9  11.9   12.2
    forl_rc+lc_k0.02_l0.5    2  76.1  69.8  77.0   87.5   0.380  1.544  263
                             5  27.3  28.3  31.8   37.4
                            10   /    12.4  12.9   13.6
    forl_rc+lc_k0.05_l0.5    2  93.7  81.0   -      -     0.292  1.224  279   (SAP only, CLI)
                             5  52.1  50.1
                            10   /    27.9
    pure RC (kappa 0.05, lam 0, r_env 165) vs PPO, same run, predictors capped at 90 s each
    (--runs ppo=... forl_rc=results/lunarlander_frontier/forl_rc_k0.05 --max-train-seconds 90):
        SAP(2/5/10) 63.6/36.5/24.5 vs 55.0/18.3/11.8, SAP_IS 79.3/43.4/25.9 vs 65.8/22.3/11.8,
        WMU 94.2/56.9/19.7 vs 76.5/26.1/12.2, Q 0.274 vs 0.528, C 1.408 vs 1.483
    state visitation, SAP_IS(PPO) full vs matched to FoRL k0.02 states:
        h=2 69.6 / 82.2, h=5 23.2 / 28.2, h=10 11.9 / 12.8  (matched is *higher* here, unlike Table 2)
    TSC intersection_v0, 10k/3k/3k, 6 epochs: fixed_time SAP(2/5/10) = 99.5 / 99.3 / 98.8, C 0.157;
        max_pressure 48.3 / 5.3 / 0.0, C 1.915 (WMU, Q skipped: controllers act on info, not obs)

Writes ``results/probes/{probes.json,probes.csv}`` (and the recorded datasets under
``results/probes/data/`` with ``--keep-data``).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import torch

from forl_ma.probes.loading import load_target
from forl_ma.probes.pipeline import probe_target
from forl_ma.probes.report import ProbeConfig, format_table, write_report
from forl_ma.probes.state_visitation import state_visitation_test
from forl_ma.probes.transformer import TransformerConfig

FRONTIER = Path("results/lunarlander_frontier")


def _finished(run: Path) -> bool:
    try:
        return (run / "model.zip").exists() and json.loads((run / "run.json").read_text()).get("status") == "completed"
    except (OSError, json.JSONDecodeError):
        return False


def discover_runs(root: Path = FRONTIER) -> dict[str, Path]:
    """{"ppo": folder, "forl": folder} found under ``root`` (see module doc)."""
    out: dict[str, Path] = {}
    if _finished(root / "ppo"):
        out["ppo"] = root / "ppo"
    cands = []
    for run in sorted(root.glob("*")):
        if run.name == "ppo" or not _finished(run):
            continue
        cfg = json.loads((run / "config.json").read_text())
        if cfg.get("method", "ppo") == "ppo" or cfg.get("horizon") != 5:
            continue
        r_env = None
        if (run / "eval.json").exists():
            r_env = json.loads((run / "eval.json").read_text()).get("r_env_mean")
        cands.append((run, float(cfg.get("kappa", 0.0)), r_env))
    if cands:
        ppo_r = None
        if "ppo" in out and (out["ppo"] / "eval.json").exists():
            ppo_r = json.loads((out["ppo"] / "eval.json").read_text()).get("r_env_mean")
        keep = [c for c in cands if ppo_r is None or c[2] is None or c[2] >= 0.9 * ppo_r - 1e-9 * abs(ppo_r)]
        pool = keep or cands
        out["forl"] = max(pool, key=lambda c: c[1])[0]
    return out


def train_missing(runs: dict[str, Path], steps: int, root: Path) -> dict[str, Path]:
    from forl_ma.envs.spec import EnvSpec
    from forl_ma.runs.config import RunConfig
    from forl_ma.runs.training import train

    for name, method in (("ppo", "ppo"), ("forl", "rc")):
        if name in runs:
            continue
        run = root / f"{name}_{steps}"
        if not _finished(run):
            print(f"training {name} for {steps:,} steps into {run}", flush=True)
            forecast = dict(horizon=5, kappa=0.1) if method != "ppo" else None
            train(
                RunConfig.for_method(method, EnvSpec("lunarlander_v0"), forecast=forecast, timesteps=steps),
                run,
                progress_bar=False,
                print_every_s=60,
            )
        runs[name] = run
    return runs


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--suite", choices=("lunarlander", "tsc", "all"), default="lunarlander")
    p.add_argument(
        "--runs",
        nargs="*",
        default=None,
        metavar="LABEL=PATH",
        help="run folders or model zips (default: discovered under results/lunarlander_frontier)",
    )
    p.add_argument("--env", default="lunarlander_v0", help="env of model zips given in --runs")
    p.add_argument("--horizons", type=int, nargs="+", default=[2, 5, 10])
    p.add_argument("--train", type=int, default=20_000)
    p.add_argument("--val", type=int, default=5_000)
    p.add_argument("--test", type=int, default=5_000)
    p.add_argument("--epochs", type=int, default=8)
    p.add_argument("--patience", type=int, default=2)
    p.add_argument("--max-train-seconds", type=float, default=None)
    p.add_argument("--tsc-train", type=int, default=None, help="TSC dataset sizes (default: --train/--val/--test)")
    p.add_argument(
        "--state-visitation", action="store_true", help="Table 2 test: SAP_IS(PPO) on states matched to FoRL"
    )
    p.add_argument(
        "--train-missing",
        type=int,
        default=0,
        metavar="STEPS",
        help="train missing PPO/FoRL RC L=5 runs for STEPS steps (off by default)",
    )
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="results/probes")
    p.add_argument("--keep-data", action="store_true", help="save recorded datasets under OUT/data")
    p.add_argument("--no-progress", action="store_true")
    args = p.parse_args(argv)
    torch.set_num_threads(args.threads)
    out = Path(args.out)
    cfg = ProbeConfig(
        horizons=tuple(args.horizons),
        model=TransformerConfig(
            max_epochs=args.epochs, patience=args.patience, max_seconds=args.max_train_seconds, seed=args.seed
        ),
        progress=not args.no_progress,
    )
    sizes = (args.train, args.val, args.test)
    rows, extra, t0 = [], {}, time.perf_counter()
    budget = {
        "train/val/test transitions": sizes,
        "max_epochs": args.epochs,
        "patience": args.patience,
        "max_train_seconds": args.max_train_seconds,
        "horizons": args.horizons,
    }

    def run(label, target_spec, env=None, n=sizes):
        target = load_target(target_spec, env_name=env, label=label)
        ds_dir = out / "data" / label if args.keep_data else None
        t1 = time.perf_counter()
        rep, ds = probe_target(target, cfg, *n, seed=args.seed, dataset_dir=ds_dir)
        for r in rep["rows"]:
            r["target"] = str(target_spec)
            r["train_info"] = (
                {k: target.info.get("run", {}).get(k) for k in ("timesteps", "steps_per_s", "status")}
                if target.info.get("kind") == "run"
                else None
            )
            r["probe_seconds"] = time.perf_counter() - t1
        rows.extend(rep["rows"])
        print(format_table(rep["rows"]), flush=True)
        if hasattr(target.env, "close"):
            target.env.close()
        return ds

    datasets = {}
    if args.suite in ("lunarlander", "all"):
        if args.runs:
            runs = {}
            for item in args.runs:
                label, _, path = item.partition("=")
                runs[label if path else Path(label).name] = Path(path or label)
        else:
            runs = discover_runs()
            if args.train_missing:
                runs = train_missing(runs, args.train_missing, out / "runs")
            if not runs:
                print(
                    f"no finished runs under {FRONTIER} (run benchmarks/lunarlander_frontier.py, pass --runs, "
                    "or --train-missing STEPS)",
                    file=sys.stderr,
                )
                return 2
        budget["runs"] = {k: str(v) for k, v in runs.items()}
        for label, path in runs.items():
            datasets[label] = run(label, str(path), env=args.env)
        by = {r["label"]: r for r in rows}
        if "ppo" in by and "forl" in by and 5 in args.horizons:
            a, b = by["ppo"]["SAP"].get(5), by["forl"]["SAP"].get(5)
            extra["claim_SAP5_forl_gt_ppo"] = {
                "ppo": a,
                "forl": b,
                "holds": bool(a is not None and b is not None and b > a),
            }
        if args.state_visitation and "ppo" in datasets and "forl" in datasets:
            da, db = datasets["ppo"], datasets["forl"]
            agent = da.agents[0]
            extra["state_visitation"] = state_visitation_test(
                da.get("train", agent),
                da.get("val", agent),
                da.get("test", agent),
                db.get("test", agent),
                da.action_specs[agent],
                cfg.horizons,
                use_hidden=True,
                cfg=cfg.model,
            )
    if args.suite in ("tsc", "all"):
        n = sizes if args.tsc_train is None else (args.tsc_train, args.val, args.test)
        for kind in ("fixed_time", "max_pressure"):
            run(kind, f"controller:{kind}", env="intersection_v0", n=n)
    seconds = time.perf_counter() - t0
    report = {"rows": rows, "meta": {"budget": budget, "seconds": seconds, "config": None}, **extra}
    print("\n=== forecastability probes (reduced budget) ===")
    print(
        f"dataset sizes train/val/test = {sizes}; Transformer max {args.epochs} epochs, patience {args.patience}; "
        f"{seconds / 60:.1f} min"
    )
    print(format_table(rows))
    for r in rows:
        vl = r.get("variable_length")
        if vl:
            print(f"variable-length forecast (Fig. 4b) of {r['label']}: accuracy % / kept % per h")
            for tau in vl["thresholds"]:
                acc = vl["accuracy"][tau]

                def cell(h, acc=acc, tau=tau, vl=vl):
                    shown = "  -  " if acc[h] != acc[h] else f"{100 * acc[h]:5.1f}"
                    return f"h={h}: {shown}/{100 * vl['retention'][tau][h]:5.1f}"

                cells = "  ".join(cell(h) for h in vl["horizons"])
                print(f"  tau={tau:<5} {cells}")
    if "claim_SAP5_forl_gt_ppo" in extra:
        c = extra["claim_SAP5_forl_gt_ppo"]
        print(
            f"claim SAP(5) FoRL > PPO: FoRL {100 * c['forl']:.1f}% vs PPO {100 * c['ppo']:.1f}% -> "
            f"{'holds' if c['holds'] else 'does NOT hold'} (paper at 5M steps: 85% vs 49%)"
        )
    if "state_visitation" in extra:
        s = extra["state_visitation"]
        print(
            "state visitation (SAP_IS on PPO, full vs matched to FoRL states): "
            + "  ".join(f"h={h} {100 * s['full'][h]:.1f}/{100 * s['matched'][h]:.1f}%" for h in cfg.horizons)
        )
    js, cs = write_report(report, out / "probes.json")
    print(f"wrote {js} and {cs}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
