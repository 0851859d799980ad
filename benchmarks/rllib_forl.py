"""RLlib PPO with FoRL on LunarLander (L = 5): RC only against RC+LC at the same budget, and
RLlib's steps/s against the library's own ``train()`` on the same machine.

Two phases in one process (torch 1 thread, everything in the driver: ``num_env_runners=0``,
8 envs per runner — the fastest RLlib layout measured on 2 cores):

1. **speed**, alternated ``--rounds`` times: one RLlib PPO iteration (8 192 steps) and one
   ``train()`` rollout + update (8 envs × 1 024 steps, batch 64, 4 epochs: the library's
   LunarLander defaults, which the RLlib config mirrors) on the same FoRL env; each figure is
   the steady-state rate of one iteration (the time from the end of the previous update to the
   end of this one: sampling + update, no set-up).
2. **learning**: RLlib PPO ``rc`` (κ, λ = 0) and ``rc+lc`` (κ, λ) trained with the same
   budget and seed, their iterations interleaved (so load changes hit both); the library's
   callback (:class:`~forl_ma.integrations.rllib.FoRLMetrics`) gives r_env and IF(5) of the
   training rollouts (mean of the last 3 iterations); then each policy is saved
   (:func:`~forl_ma.integrations.rllib.save_checkpoint`) and evaluated deterministically by
   the library (:func:`~forl_ma.runs.evaluation.evaluate_policy` with the RLModule as a probe
   policy).

    nice -n 10 python benchmarks/rllib_forl.py --timesteps 200000 --out results/rllib_forl
    forl-ma probe results/rllib_forl/rc+lc --trust-pickle --horizons 5 --train 20000 --val 5000 --test 5000

Writes ``summary.json`` into ``--out`` and prints it. One seed by default: a learning claim
from it is one seed's.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import tempfile
import time
from pathlib import Path

import torch as th

from forl_ma.envs.spec import EnvSpec
from forl_ma.forl.spec import ForecastSpec, LossConditioningSpec
from forl_ma.integrations.rllib import forl_ppo_config, save_checkpoint
from forl_ma.integrations.rllib.policy import probe_parts
from forl_ma.runs.config import AlgoSpec, RunConfig
from forl_ma.runs.evaluation import evaluate_policy
from forl_ma.runs.training import train
from forl_ma.utils import write_json_atomic

#: the library's LunarLander PPO settings (forl_ma.runs.config.ENV_DEFAULTS), for RLlib
ROLLOUT = 8 * 1024


def rllib_config(spec: EnvSpec, method: str, lam: float, seed: int):
    config = forl_ppo_config(
        spec, method, lam=lam if method != "rc" else None, num_env_runners=0, num_envs_per_env_runner=8, seed=seed
    )
    return config.training(
        train_batch_size_per_learner=ROLLOUT,
        minibatch_size=64,
        num_epochs=4,
        lr=3e-4,
        gamma=0.999,
        lambda_=0.98,
        entropy_coeff=0.01,
        clip_param=0.2,
        vf_loss_coeff=0.5,
        vf_clip_param=float("inf"),  # SB3 does not clip the value loss (RLlib's 10 stalls the critic)
        grad_clip=0.5,
        grad_clip_by="global_norm",
        use_kl_loss=False,
    )


def speed(spec: EnvSpec, rounds: int, seed: int) -> dict:
    """Alternated steady-state steps/s of RLlib and train() (module docstring)."""
    algo = rllib_config(spec, "rc+lc", 0.5, seed).build_algo()
    algo.train()  # warm-up iteration
    rllib, library, split = [], [], []
    try:
        for _ in range(rounds):
            t = time.perf_counter()
            timers = algo.train().get("timers", {})
            rllib.append(ROLLOUT / (time.perf_counter() - t))
            split.append({k: timers.get(k) for k in ("env_runner_sampling_timer", "learner_update_timer")})
            stamps: list[float] = []
            config = RunConfig.for_method(
                "rc+lc",
                EnvSpec("lunarlander_v0"),
                forecast=spec.forecast,
                algo=AlgoSpec(seed=seed, torch_threads=1),
                timesteps=2 * ROLLOUT,
            )
            with tempfile.TemporaryDirectory() as tmp:
                train(
                    config,
                    Path(tmp) / "run",
                    print_every_s=None,
                    on_rollout=lambda row, stamps=stamps: stamps.append(time.perf_counter()),
                )
            library.append(ROLLOUT / (stamps[1] - stamps[0]))
    finally:
        algo.stop()
    return {
        "rllib_steps_per_s": rllib,
        "train_steps_per_s": library,
        "ratio_train_over_rllib": [b / a for a, b in zip(rllib, library)],
        "rllib_timers_s": split,  # RLlib's own split of an iteration: sampling, learner update (EMA)
        "loadavg_after": os.getloadavg(),
    }


def learning(
    spec: EnvSpec, timesteps: int, lam: float, seed: int, out: Path, episodes: int, checkpoint_every: int = 0
) -> dict:
    algos = {m: rllib_config(spec, m, lam, seed).build_algo() for m in ("rc", "rc+lc")}
    history: dict[str, list[dict]] = {m: [] for m in algos}
    t0 = time.perf_counter()
    try:
        for i in range(-(-timesteps // ROLLOUT)):
            for m, algo in algos.items():
                runners = algo.train()["env_runners"]
                row = {k: float(v) for k, v in runners.items() if k.startswith("forl/") and not k.startswith("forl/_")}
                row["steps"] = float(runners.get("num_env_steps_sampled_lifetime", 0))
                row["episode_return_mean"] = float(runners.get("episode_return_mean", float("nan")))
                history[m].append(row)
                print(json.dumps({"method": m, **row}), flush=True)
            write_json_atomic(out / "progress.json", history)  # a killed run keeps its curves
            if checkpoint_every and (i + 1) % checkpoint_every == 0:
                for m, algo in algos.items():
                    save_checkpoint(algo, out / m)
        paths = {m: save_checkpoint(algo, out / m) for m, algo in algos.items()}
    finally:
        for algo in algos.values():
            algo.stop()
    result: dict = {"wall_s": time.perf_counter() - t0}
    for m, rows in history.items():
        last = rows[-3:]
        env, policies, _ = probe_parts(paths[m], trust_pickle=True)
        env.close()
        ev = evaluate_policy(policies, spec, episodes=episodes, deterministic=True, seed=1000)
        result[m] = {
            "train_r_env_last3": sum(r["forl/r_env"] for r in last) / len(last),
            "train_r_pred_last3": sum(r["forl/r_pred"] for r in last) / len(last),
            "train_IF_5_last3": sum(r["forl/IF_5"] for r in last) / len(last),
            "eval_r_env_mean": ev["r_env_mean"],
            "eval_r_env_std": ev["r_env_std"],
            "eval_IF": {str(h): v for h, v in ev.get("IF", {}).items()},
            "checkpoint": str(paths[m]),
            "history": rows,
        }
    return result


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--timesteps", type=int, default=200_000, help="env steps per method")
    p.add_argument("--kappa", type=float, default=0.1)
    p.add_argument("--lam", type=float, default=LossConditioningSpec().lam)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--rounds", type=int, default=3, help="alternated speed rounds")
    p.add_argument("--episodes", type=int, default=10, help="evaluation episodes")
    p.add_argument("--skip-speed", action="store_true")
    p.add_argument("--speed-only", action="store_true")
    p.add_argument(
        "--checkpoint-every", type=int, default=0, help="save both policies every N iterations (0: at the end)"
    )
    p.add_argument("--out", type=Path, default=Path("results/rllib_forl"))
    args = p.parse_args()
    th.set_num_threads(1)
    import ray

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    spec = EnvSpec("lunarlander_v0", forecast=ForecastSpec(horizon=5, kappa=args.kappa))
    args.out.mkdir(parents=True, exist_ok=True)
    summary: dict = {
        "env": spec.to_dict(),
        "seed": args.seed,
        "timesteps": args.timesteps,
        "lam": args.lam,
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version(), "loadavg_start": os.getloadavg()},
    }
    if not args.skip_speed:
        summary["speed"] = speed(spec, args.rounds, args.seed)
        print(json.dumps({"speed": summary["speed"]}), flush=True)
    if args.speed_only:
        write_json_atomic(args.out / "speed.json", summary)
        return
    summary["learning"] = learning(
        spec, args.timesteps, args.lam, args.seed, args.out.absolute(), args.episodes, args.checkpoint_every
    )
    summary["machine"]["loadavg_end"] = os.getloadavg()
    write_json_atomic(args.out / "summary.json", summary)
    brief = {m: {k: v for k, v in r.items() if k != "history"} for m, r in summary["learning"].items() if m != "wall_s"}
    print(json.dumps({"speed": summary.get("speed"), "learning": brief}, indent=1))


if __name__ == "__main__":
    main()
