"""``forl-ma`` command line: train, evaluate, probe, demo.

    forl-ma train --env lunarlander_v0 --method rc+lc -L 5 --kappa 0.05 --lam 0.5 \\
                  --timesteps 1000000 --seed 0 --n-envs 8 --out runs/ll_forl
    forl-ma evaluate runs/ll_forl --episodes 20
    forl-ma demo
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from forl_ma.agents.forl_ppo import ENTROPY_HEADS
from forl_ma.runs.training import ALGOS, METHODS, TrainConfig
from forl_ma.utils.cli_args import json_object


def _add_train(sub) -> None:
    p = sub.add_parser("train", help="train PPO or a FoRL agent; writes a run folder")
    p.add_argument("--env", default="lunarlander_v0", help="registered env name (see forl_ma.envs.ENV_MODULES)")
    p.add_argument("--env-kwargs", type=json_object, default={}, help="JSON object of env options")
    p.add_argument("--method", choices=METHODS, default="rc+lc")
    p.add_argument("--algo", choices=ALGOS, default="ppo")
    p.add_argument("-L", "--horizon", type=int, default=5, help="forecast horizon L (executed action included)")
    p.add_argument("--kappa", type=float, default=0.1, help="RC weight κ per mismatching forecast (eq. 8)")
    p.add_argument("--beta", type=float, default=1.0, help="decay β over forecast distance (eq. 8-9)")
    p.add_argument("--lam", type=float, default=0.5, help="LC weight λ of the forecast loss (eq. 10)")
    p.add_argument("--no-feedback", action="store_true", help="ablation FoRL_-FAO: no forecasts in the observation")
    p.add_argument("--entropy-heads", choices=ENTROPY_HEADS, default="all",
                   help="heads the entropy bonus covers: all L (SB3's default) or the executed one")
    p.add_argument("--timesteps", type=int, default=1_000_000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--n-envs", type=int, default=None, help="parallel env copies (default per env)")
    p.add_argument("--subprocess", action=argparse.BooleanOptionalAction, default=None,
                   help="one worker process per env copy (default: on for SUMO envs, which libsumo needs)")
    p.add_argument("--algo-kwargs", type=json_object, default={}, help="JSON object of SB3 hyperparameters")
    p.add_argument("--out", default=None, help="run folder to create (or an unfinished run of the same config to continue)")
    p.add_argument("--resume", default=None, metavar="RUN", help="continue the interrupted/killed run RUN to its target steps")
    p.add_argument("--overwrite", action="store_true", help="delete what --out holds first")
    p.add_argument("--checkpoint-every", type=int, default=None, help="steps between checkpoints (default 10,000)")


def _add_evaluate(sub) -> None:
    p = sub.add_parser("evaluate", help="evaluate a run folder: r_env and IF(h); writes JSON")
    p.add_argument("run", help="run folder made by `forl-ma train`")
    p.add_argument("--episodes", type=int, default=20)
    p.add_argument("--stochastic", action="store_true", help="sample actions instead of the mode")
    p.add_argument("--seed", type=int, default=10_000)
    p.add_argument("--env-kwargs", type=json_object, default={}, help="JSON env options overriding the run's")
    p.add_argument("--json", default=None, help="output file (default RUN/eval.json)")
    p.add_argument("--trust-pickle", action="store_true", help="also read SB3 .zip models (unpickling runs code: only your own files)")


def _add_finetune(sub) -> None:
    p = sub.add_parser("finetune", help="continue training a run under changed env options (e.g. GLOSA on)")
    p.add_argument("run", help="run folder made by `forl-ma train`")
    p.add_argument("--env-kwargs", type=json_object, default={}, help="JSON env options merged into the run's")
    p.add_argument("--timesteps", type=int, required=True)
    p.add_argument("--out", required=True, help="run folder to create")
    p.add_argument("--trust-pickle", action="store_true", help="also read SB3 .zip models (unpickling runs code: only your own files)")


def cmd_finetune(a) -> int:
    from forl_ma.runs.training import finetune

    run_dir = finetune(a.run, a.out, a.timesteps, a.env_kwargs, trust_pickle=a.trust_pickle)
    print(f"fine-tuned run saved in {run_dir}")
    return 0


def cmd_train(a) -> int:
    from forl_ma.runs.training import resume, train

    if a.resume is not None:
        print(f"run saved in {resume(a.resume, checkpoint_every=a.checkpoint_every)}")
        return 0
    if a.out is None:
        raise ValueError("--out (or --resume RUN) is required")

    cfg = TrainConfig(
        env=a.env, env_kwargs=a.env_kwargs, method=a.method, algo=a.algo, horizon=a.horizon, kappa=a.kappa,
        beta=a.beta, lam=a.lam, entropy_heads=a.entropy_heads, feedback=not a.no_feedback, timesteps=a.timesteps, seed=a.seed,
        n_envs=a.n_envs, subprocess=a.subprocess, algo_kwargs=a.algo_kwargs,
    )
    run_dir = train(cfg, a.out, overwrite=a.overwrite, checkpoint_every=a.checkpoint_every)
    print(f"run saved in {run_dir}")
    return 0


def cmd_evaluate(a) -> int:
    from forl_ma.runs.evaluation import evaluate_policy
    from forl_ma.runs.run_folder import status
    from forl_ma.runs.training import EnvFactory, load_run
    from forl_ma.utils import write_json_atomic

    config, model = load_run(a.run, trust_pickle=a.trust_pickle)
    state = status(a.run) if (Path(a.run) / "run.json").exists() else "of unknown status"
    if state != "finished":
        print(f"note: run {a.run} is {state}; evaluating its last checkpoint", file=sys.stderr)
    result = evaluate_policy(model, EnvFactory.from_config(config, **a.env_kwargs), episodes=a.episodes,
                             deterministic=not a.stochastic, seed=a.seed)
    out = Path(a.json) if a.json else Path(a.run) / "eval.json"
    write_json_atomic(out, {"run": str(a.run), "config": config.to_dict(), **result})
    print(format_evaluation(result))
    print(f"written to {out}")
    return 0


def format_evaluation(result: dict) -> str:
    lines = [f"episodes {result['episodes']} ({'deterministic' if result['deterministic'] else 'stochastic'})",
             f"r_env  {result['r_env_mean']:.2f} ± {result['r_env_std']:.2f}"]
    for h, v in result.get("IF", {}).items():
        lines.append(f"IF({h})  {100 * v:.1f} %")
    for h, v in result.get("ERR", {}).items():
        lines.append(f"ERR({h}) {v:.4f}")
    return "\n".join(lines)


def cmd_status(a) -> int:
    from forl_ma.runs.run_folder import status

    print(status(a.run))
    return 0


def cmd_demo(a) -> int:
    from forl_ma.experiments.demo import run_demo

    return run_demo(a)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="forl-ma", description="Forecasting-Conditioned RL for multi-agent coordination")
    sub = parser.add_subparsers(dest="command", required=True)
    _add_train(sub)
    _add_evaluate(sub)
    _add_finetune(sub)
    p = sub.add_parser("demo", help="the main job: PPO and FoRL signals with and without GLOSA on intersection_v0")
    p.add_argument("--out", default="results/demo")
    p.add_argument("--episodes", type=int, default=4, help="evaluation episodes (1200 s each) per row")
    p.add_argument("--checkpoints", default=None, help="folder with ppo/, forl5/, forl5_glosa_ft/ run folders "
                   "(default: the shipped ones)")
    p.add_argument("--train", action="store_true", help="train the three agents first instead of loading checkpoints")
    p.add_argument("--timesteps", type=int, default=None, help="with --train: steps per agent (default 50,000)")
    p.add_argument("--ft-timesteps", type=int, default=None, help="with --train: GLOSA fine-tuning steps (default 20,000)")
    p.add_argument("--trust-pickle", action="store_true", help="also read SB3 .zip models (unpickling runs code: only your own files)")
    p = sub.add_parser("status", help="running, finished, interrupted, failed or dead: what became of a run folder")
    p.add_argument("run", help="run folder made by `forl-ma train`")
    from forl_ma.probes.cli import add_probe_parser

    add_probe_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    a = parser.parse_args(argv)
    handlers = {"train": cmd_train, "evaluate": cmd_evaluate, "finetune": cmd_finetune, "demo": cmd_demo,
                "status": cmd_status}
    if a.command == "probe":
        from forl_ma.probes.cli import run_probe

        return run_probe(a)
    try:
        return handlers[a.command](a)
    except (ValueError, KeyError, OSError, TypeError) as exc:
        print(f"forl-ma {a.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        print(f"forl-ma {a.command}: {exc or 'interrupted'}", file=sys.stderr)
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
