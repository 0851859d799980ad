"""``forl-ma`` command line: train, evaluate, finetune, probe, demo.

    forl-ma train --env lunarlander_v0 --method rc+lc -L 5 --kappa 0.05 --lam 0.5 \\
                  --timesteps 1000000 --seed 0 --n-envs 8 --out runs/ll_forl
    forl-ma train --env pettingzoo.sisl.pursuit_v6 --method rc --timesteps 20000 --out runs/pursuit
    forl-ma evaluate runs/ll_forl --episodes 20
    forl-ma demo
    forl-ma check pettingzoo.sisl.pursuit_v6      # PettingZoo API tests + FoRL invariants; exit 1 on a failure
    forl-ma sweep sweep.toml --out sweeps/ll     # resumable trials (grid/random), table + frontier plots

The training flags are generated from the config dataclasses (:mod:`forl_ma.runs.cli_options`):
every field of :class:`~forl_ma.envs.spec.EnvSpec`, :class:`~forl_ma.forl.spec.ForecastSpec`,
:class:`~forl_ma.forl.spec.LossConditioningSpec`, :class:`~forl_ma.runs.config.AlgoSpec` and
:class:`~forl_ma.runs.config.RunConfig` is one flag, with the field's documentation as help
and the dataclass's default. Every expected failure ends as one line
``forl-ma CMD: error: ...`` and exit status 2; ``--debug`` shows the traceback instead.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import gymnasium

from forl_ma.agents.vec_env import WorkerError
from forl_ma.baselines.spec import TERLSpec
from forl_ma.envs.registry import registered_envs
from forl_ma.envs.spec import EnvSpec, SharingSpec
from forl_ma.experiments.demo import run_demo
from forl_ma.forl.spec import ENTROPY_HEADS, ForecastSpec, LossConditioningSpec
from forl_ma.probes.cli import add_probe_parser, run_probe
from forl_ma.runs.cli_options import add_fields, given_fields
from forl_ma.runs.config import ALGOS, FINETUNE_OVERRIDES, METHODS, AlgoSpec, RunConfig
from forl_ma.runs.evaluation import evaluate_policy
from forl_ma.runs.run_folder import status
from forl_ma.runs.training import CHECKPOINT_EVERY, finetune, load_run, resume, train
from forl_ma.sweeps.cli import add_sweep_parser, run_sweep_command
from forl_ma.testing.check import add_check_parser, run_check
from forl_ma.utils import write_json_atomic
from forl_ma.utils.cli_args import json_object

#: failures the command line reports in one line (exit 2): bad configs and files, OS errors,
#: a worker's error, gymnasium's checks (e.g. a negative seed), an inf action, SB3's asserts
EXPECTED_ERRORS = (
    ValueError,
    TypeError,
    KeyError,
    OSError,
    AssertionError,
    OverflowError,
    WorkerError,
    gymnasium.error.Error,
)


def _add_train(sub, common) -> None:
    p = sub.add_parser(
        "train",
        parents=[common],
        help="train PPO or a FoRL agent; writes a run folder",
        description=f"Train one run. Known env names: {', '.join(registered_envs())}; or an "
        "import path (package.module with parallel_env(), or package.module:factory).",
    )
    add_fields(p, RunConfig, only=("method", "timesteps", "partners", "groups"), choices={"method": METHODS})
    add_fields(p, EnvSpec, skip=("forecast", "chunk"))  # chunking's L is -L
    add_fields(p, ForecastSpec)
    add_fields(p, LossConditioningSpec, choices={"entropy_heads": ENTROPY_HEADS})
    add_fields(p, AlgoSpec, choices={"algo": ALGOS})
    add_fields(p, TERLSpec)
    p.add_argument(
        "--out", default=None, help="run folder to create (or an unfinished run of the same config, which is continued)"
    )
    p.add_argument(
        "--resume",
        default=None,
        metavar="RUN",
        help="continue the interrupted or killed run RUN to its "
        "target steps, from its last checkpoint (the other flags are ignored)",
    )
    p.add_argument("--overwrite", action="store_true", help="delete what --out holds first")
    p.add_argument(
        "--checkpoint-every", type=int, default=None, help=f"steps between checkpoints (default {CHECKPOINT_EVERY:,})"
    )


def _add_evaluate(sub, common) -> None:
    p = sub.add_parser("evaluate", parents=[common], help="evaluate a run folder: r_env and IF(h); writes JSON")
    p.add_argument("run", help="run folder made by `forl-ma train`")
    p.add_argument("--episodes", type=int, default=20)
    p.add_argument("--stochastic", action="store_true", help="sample actions instead of the mode")
    p.add_argument("--seed", type=int, default=10_000, help="reset seed of the first episode (episode i: seed + i)")
    p.add_argument("--env-kwargs", type=json_object, default={}, help="JSON env options overriding the run's")
    p.add_argument("--glosa", type=json_object, default=None, help="JSON GLOSA options replacing the run's")
    p.add_argument("--json", default=None, help="output file (default RUN/eval.json)")
    p.add_argument(
        "--trust-pickle",
        action="store_true",
        help="also read SB3 .zip models and file-writing SUMO options (runs code: only your own files)",
    )


def _add_finetune(sub, common) -> None:
    p = sub.add_parser(
        "finetune",
        parents=[common],
        help="continue training a run under changed env options (e.g. GLOSA on) or FoRL weights",
    )
    p.add_argument("run", help="run folder made by `forl-ma train`")
    p.add_argument("--env-kwargs", type=json_object, default={}, help="JSON env options merged into the run's")
    p.add_argument("--glosa", type=json_object, default=None, help="JSON GLOSA options (GlosaConfig fields)")
    add_fields(p, ForecastSpec, only=FINETUNE_OVERRIDES)
    add_fields(p, LossConditioningSpec, only=FINETUNE_OVERRIDES, choices={"entropy_heads": ENTROPY_HEADS})
    p.add_argument("--timesteps", type=int, required=True)
    p.add_argument("--out", required=True, help="run folder to create")
    p.add_argument(
        "--trust-pickle",
        action="store_true",
        help="also read SB3 .zip models and file-writing SUMO options (runs code: only your own files)",
    )


def train_config(a: argparse.Namespace) -> RunConfig:
    """The :class:`RunConfig` of a parsed ``forl-ma train`` command line (validated)."""
    env = given_fields(a, EnvSpec)
    kwargs = dict(env.pop("kwargs", {}))
    if "glosa" in kwargs:  # the form of forl-ma ≤ 0.1: --env-kwargs '{"glosa": {...}}'
        env["glosa"] = {**kwargs.pop("glosa"), **env.get("glosa", {})}
    if "sharing" in env:
        env["sharing"] = SharingSpec(**env["sharing"])
    run = given_fields(a, RunConfig)
    method = run.pop("method", RunConfig.method)
    forecast, loss = given_fields(a, ForecastSpec), given_fields(a, LossConditioningSpec)
    terl = given_fields(a, TERLSpec)
    if terl:
        run["terl"] = terl
    return RunConfig.for_method(
        method,
        EnvSpec(kwargs=kwargs, **env),
        forecast=forecast or None,
        loss=loss or None,
        algo=AlgoSpec(**given_fields(a, AlgoSpec)),
        **run,
    )


def cmd_train(a) -> int:
    if a.resume is not None:
        print(f"run saved in {resume(a.resume, checkpoint_every=a.checkpoint_every)}")
        return 0
    if a.out is None:
        raise ValueError("--out (or --resume RUN) is required")
    run_dir = train(train_config(a), a.out, overwrite=a.overwrite, checkpoint_every=a.checkpoint_every)
    print(f"run saved in {run_dir}")
    return 0


def cmd_finetune(a) -> int:
    overrides = {**given_fields(a, ForecastSpec), **given_fields(a, LossConditioningSpec)}
    run_dir = finetune(
        a.run, a.out, a.timesteps, a.env_kwargs, overrides=overrides, glosa=a.glosa, trust_pickle=a.trust_pickle
    )
    print(f"fine-tuned run saved in {run_dir}")
    return 0


def cmd_evaluate(a) -> int:
    out = Path(a.json) if a.json else Path(a.run) / "eval.json"
    if out.is_dir():
        raise IsADirectoryError(f"--json {out} is a folder; give a file name")
    config, model = load_run(a.run, trust_pickle=a.trust_pickle)
    state = status(a.run) if (Path(a.run) / "run.json").exists() else "of unknown status"
    if state != "finished":
        print(f"note: run {a.run} is {state}; evaluating its last checkpoint", file=sys.stderr)
    env = config.env.replace(kwargs=a.env_kwargs, **({"glosa": a.glosa} if a.glosa is not None else {}))
    result = evaluate_policy(model, env, episodes=a.episodes, deterministic=not a.stochastic, seed=a.seed)
    write_json_atomic(out, {"run": str(a.run), "config": config.to_dict(), **result})
    print(format_evaluation(result))
    print(f"written to {out}")
    return 0


def format_evaluation(result: dict) -> str:
    lines = [
        f"episodes {result['episodes']} ({'deterministic' if result['deterministic'] else 'stochastic'})",
        f"r_env  {result['r_env_mean']:.2f} ± {result['r_env_std']:.2f}",
    ]
    for h, v in result.get("IF", {}).items():
        lines.append(f"IF({h})  {100 * v:.1f} %")
    for h, v in result.get("ERR", {}).items():
        lines.append(f"ERR({h}) {v:.4f}")
    return "\n".join(lines)


def cmd_demo(a) -> int:
    return run_demo(a)


def cmd_status(a) -> int:
    print(status(a.run))
    return 0


def build_parser() -> argparse.ArgumentParser:
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument(
        "--debug", action="store_true", default=argparse.SUPPRESS, help="show the full traceback of an error"
    )
    parser = argparse.ArgumentParser(
        prog="forl-ma", description="Forecasting-Conditioned RL for multi-agent coordination"
    )
    parser.add_argument("--debug", action="store_true", help="show the full traceback of an error")
    sub = parser.add_subparsers(dest="command", required=True)
    _add_train(sub, common)
    _add_evaluate(sub, common)
    _add_finetune(sub, common)
    p = sub.add_parser(
        "demo", parents=[common], help="the main job: PPO and FoRL signals with and without GLOSA on intersection_v0"
    )
    p.add_argument("--out", default="results/demo")
    p.add_argument("--episodes", type=int, default=4, help="evaluation episodes (1200 s each) per row")
    p.add_argument(
        "--checkpoints",
        default=None,
        help="folder with ppo/, forl5/, forl5_glosa_ft/ run folders (default: the shipped ones)",
    )
    p.add_argument("--train", action="store_true", help="train the three agents first instead of loading checkpoints")
    p.add_argument("--timesteps", type=int, default=None, help="with --train: steps per agent (default 50,000)")
    p.add_argument(
        "--ft-timesteps", type=int, default=None, help="with --train: GLOSA fine-tuning steps (default 20,000)"
    )
    p.add_argument(
        "--trust-pickle",
        action="store_true",
        help="also read SB3 .zip models (unpickling runs code: only your own files)",
    )
    p = sub.add_parser(
        "status",
        parents=[common],
        help="running, finished, interrupted, stopped, failed or dead: what became of a run folder",
    )
    p.add_argument("run", help="run folder made by `forl-ma train`")
    add_probe_parser(sub, parents=[common])
    add_check_parser(sub, parents=[common])
    add_sweep_parser(sub, parents=[common])
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run one ``forl-ma`` command; returns the exit status (2 for an expected failure)."""
    parser = build_parser()
    a = parser.parse_args(argv)
    handlers = {
        "train": cmd_train,
        "evaluate": cmd_evaluate,
        "finetune": cmd_finetune,
        "demo": cmd_demo,
        "probe": run_probe,
        "check": run_check,
        "status": cmd_status,
        "sweep": run_sweep_command,
    }
    try:
        return handlers[a.command](a)
    except KeyboardInterrupt as exc:
        print(f"forl-ma {a.command}: {exc or 'interrupted'}", file=sys.stderr)
        return 130
    except EXPECTED_ERRORS as exc:
        if a.debug:
            raise
        print(f"forl-ma {a.command}: error: {error_line(exc)}", file=sys.stderr)
        return 2


def error_line(exc: BaseException) -> str:
    """One line for an expected failure: its message (a worker's error without the worker's
    traceback; a KeyError without quotes), else the exception's type."""
    if isinstance(exc, KeyError) and exc.args:
        text = str(exc.args[0])
    elif isinstance(exc, OSError) and exc.filename is not None and exc.strerror:
        text = f"{exc.filename}: {exc.strerror}"
    else:
        text = str(exc)
    text = text.strip().splitlines()[0] if text.strip() else ""
    return text or type(exc).__name__


if __name__ == "__main__":
    raise SystemExit(main())
