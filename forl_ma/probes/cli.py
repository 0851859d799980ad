"""``forl-ma probe``: forecastability probes for run folders, model zips and scripted controllers.

    forl-ma probe results/lunarlander_frontier/ppo results/lunarlander_frontier/forl_rc_k0.1 \\
        --horizons 2 5 10 --train 100000 --val 50000 --test 50000 --out results/probe_ll
    forl-ma probe controller:fixed_time controller:max_pressure --env intersection_v0 --horizons 2 5 10

Prints the table (IF, SAP, SAP_IS, WMU per horizon; Q; C) for every agent of every target and
writes ``probe_report.json`` / ``probe_report.csv`` into ``--out``. With two targets and
``--state-visitation`` it also runs the Table 2 test (SAP_IS trained on the first target's
data, evaluated on the nearest-neighbour subset matched to the second's test states).

Wiring (forl_ma/cli.py): ``add_probe_parser(subparsers)`` adds the sub-command and ``main``
calls :func:`run_probe`; a bad input raises, and ``forl-ma``'s error boundary prints it as one
line (exit status 2).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from forl_ma.probes.loading import load_target
from forl_ma.probes.pipeline import probe_target, target_key
from forl_ma.probes.report import ProbeConfig, format_table, write_report
from forl_ma.probes.state_visitation import state_visitation_test
from forl_ma.probes.transformer import TransformerConfig
from forl_ma.utils.cli_args import json_object, positive_int

__all__ = ["add_probe_parser", "run_probe"]


def add_probe_parser(subparsers, parents: list[argparse.ArgumentParser] = ()) -> argparse.ArgumentParser:
    """Add the ``probe`` sub-command to an ``argparse`` sub-parsers object; returns it."""
    p = subparsers.add_parser(
        "probe",
        parents=list(parents),
        help="forecastability probes (IF, SAP, SAP_IS, WMU, Q, C) for runs, model zips or controllers",
        description=__doc__.split("\n\n")[0],
    )
    p.add_argument(
        "targets",
        nargs="+",
        metavar="RUN_OR_CONTROLLER",
        help="run folder (config.json + checkpoints/), SB3 model .zip or RLlib checkpoint (both --trust-pickle), "
        "or controller:NAME",
    )
    p.add_argument("--env", default=None, help="env name or import path (needed for model zips and controllers)")
    p.add_argument("--env-kwargs", type=json_object, default={}, help="JSON object of env options")
    p.add_argument("--horizons", type=positive_int, nargs="+", default=[2, 5, 10], help="forecast horizons h")
    p.add_argument("--train", type=positive_int, default=100_000, help="training transitions (env steps)")
    p.add_argument("--val", type=positive_int, default=50_000, help="validation transitions")
    p.add_argument("--test", type=positive_int, default=50_000, help="test transitions")
    p.add_argument("--epochs", type=positive_int, default=30, help="max training epochs per predictor")
    p.add_argument("--patience", type=positive_int, default=3, help="early-stopping patience (epochs)")
    p.add_argument("--max-train-seconds", type=float, default=None, help="wall-time cap per predictor")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--stochastic", action="store_true", help="record with sampled actions instead of the mode")
    p.add_argument("--no-sap", action="store_true")
    p.add_argument("--no-sap-is", action="store_true")
    p.add_argument("--no-wmu", action="store_true")
    p.add_argument("--no-q", action="store_true")
    p.add_argument("--q-sigma", type=float, default=0.05, help="Q neighbourhood: noise of sigma x state std")
    p.add_argument("--q-samples", type=positive_int, default=2000)
    p.add_argument(
        "--trust-pickle",
        action="store_true",
        help="also read SB3 .zip models and RLlib checkpoints (unpickling runs code: only your own files)",
    )
    p.add_argument("--forl-horizon", type=int, default=None, help="FoRL L for a continuous model zip")
    p.add_argument(
        "--dataset-dir",
        default=None,
        help="folder for recorded datasets (one sub-folder per target, named by a content hash of "
        "its config and weights; reused when present)",
    )
    p.add_argument(
        "--state-visitation",
        action="store_true",
        help="with two targets: Table 2 test, SAP_IS of target 1 on the subset matched to target 2",
    )
    p.add_argument("--threads", type=int, default=1, help="torch threads")
    p.add_argument("--out", default="results/probe", help="output folder for probe_report.json/.csv")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(func=run_probe)
    return p


def run_probe(args: argparse.Namespace) -> int:
    """Run the probes named by ``args`` (see :func:`add_probe_parser`); returns 0. Bad input
    raises (``forl-ma``'s error boundary turns it into one line and exit status 2)."""
    import torch  # optional heavy dependency: only a probe run needs it

    torch.set_num_threads(max(1, args.threads))
    cfg = ProbeConfig(
        horizons=tuple(sorted(set(args.horizons))),
        model=TransformerConfig(
            max_epochs=args.epochs, patience=args.patience, max_seconds=args.max_train_seconds, seed=args.seed
        ),
        sap=not args.no_sap,
        sap_is=not args.no_sap_is,
        wmu=not args.no_wmu,
        q=not args.no_q,
        q_sigma=args.q_sigma,
        q_samples=args.q_samples,
        progress=not args.no_progress,
    )
    if args.state_visitation and len(args.targets) != 2:
        raise ValueError("--state-visitation needs exactly two targets (A, B)")
    forl = {"horizon": args.forl_horizon} if args.forl_horizon else None
    rows, datasets, t0 = [], [], time.perf_counter()
    try:
        for i, tgt in enumerate(args.targets):
            target = load_target(
                tgt,
                env_name=args.env,
                env_kwargs=args.env_kwargs,
                forl=forl,
                deterministic=not args.stochastic,
                trust_pickle=args.trust_pickle,
            )
            if any(t.label == target.label for t, _ in datasets):
                target.label = f"{target.label}#{i}"
            ds_dir = (
                None
                if args.dataset_dir is None
                else (
                    Path(args.dataset_dir)
                    / f"{target.label.replace('/', '_')}-{target_key(target, not args.stochastic)[:16]}"
                )
            )
            report, ds = probe_target(
                target,
                cfg,
                args.train,
                args.val,
                args.test,
                seed=args.seed,
                dataset_dir=ds_dir,
                deterministic=not args.stochastic,
            )
            rows.extend(report["rows"])
            datasets.append((target, ds))
        full = {
            "rows": rows,
            "meta": {"targets": args.targets, "config": report["meta"]["config"], "seconds": time.perf_counter() - t0},
        }
        if args.state_visitation:
            (ta, da), (tb, db) = datasets
            sv = {}
            for agent in da.agents:
                if agent not in db.agents:
                    continue
                sv[agent] = state_visitation_test(
                    da.get("train", agent),
                    da.get("val", agent),
                    da.get("test", agent),
                    db.get("test", agent),
                    da.action_specs[agent],
                    cfg.horizons,
                    use_hidden=da.get("train", agent).hidden is not None,
                    cfg=cfg.model,
                    progress=cfg.progress,
                )
            full["state_visitation"] = {"A": ta.label, "B": tb.label, "per_agent": sv}
    finally:
        for target, _ in datasets:
            if hasattr(target.env, "close"):
                target.env.close()
    print(format_table(full))
    if "state_visitation" in full:
        s = full["state_visitation"]
        for agent, r in s["per_agent"].items():
            line = "  ".join(
                f"h={h}: full {100 * r['full'][h]:.1f}% / matched {100 * r['matched'][h]:.1f}%" for h in cfg.horizons
            )
            print(f"state visitation ({r['variant']} on {s['A']}, matched to {s['B']}) {agent}: {line}")
    js, cs = write_report(full, Path(args.out) / "probe_report.json")
    print(f"wrote {js} and {cs}")
    return 0
