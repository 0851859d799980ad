"""Training-speed overhead of FoRL: FoRL-PPO (RC+LC, L=5) against plain SB3 PPO on LunarLander.

Same network (256-256), same hyperparameters, same vectorisation (forl-ma's ParallelVecEnv,
8 env copies in-process), one torch thread each. Rounds are interleaved (PPO, FoRL, PPO, FoRL,
…) so that load from anything else on the machine hits both alike; each round trains a fresh
model for ``--steps`` steps and times ``learn`` only.

    python benchmarks/overhead.py --rounds 3 --steps 32768

Prints steps/s per round, the medians and their ratio (FoRL / PPO); writes
``results/overhead/overhead.json``.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time

import torch as th

from forl_ma.envs.spec import EnvSpec
from forl_ma.runs.config import AlgoSpec, RunConfig
from forl_ma.runs.training import build_model, build_vec_env
from forl_ma.utils import write_json_atomic


def time_one(method: str, steps: int, seed: int) -> float:
    forl = method != "ppo"
    cfg = RunConfig.for_method(
        method,
        EnvSpec("lunarlander_v0"),
        forecast=dict(horizon=5, kappa=0.05 if "rc" in method else 0.0) if forl else None,
        loss=dict(lam=0.5 if "lc" in method else 0.0) if forl else None,
        timesteps=steps,
        algo=AlgoSpec(seed=seed),
    ).resolved()
    venv = build_vec_env(cfg)
    model = build_model(cfg, venv)
    t0 = time.perf_counter()
    model.learn(steps)
    elapsed = time.perf_counter() - t0
    venv.close()
    return model.num_timesteps / elapsed


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--steps", type=int, default=32768)
    p.add_argument("--out", default="results/overhead/overhead.json")
    a = p.parse_args(argv)
    th.set_num_threads(1)
    rates: dict[str, list[float]] = {"ppo": [], "rc+lc": []}
    for r in range(a.rounds):
        for method in ("ppo", "rc+lc"):
            rate = time_one(method, a.steps, seed=r)
            rates[method].append(rate)
            print(f"round {r}: {method:<6} {rate:8.0f} steps/s", flush=True)
    ppo, forl = statistics.median(rates["ppo"]), statistics.median(rates["rc+lc"])
    ratio = forl / ppo
    print(f"\nmedian steps/s   PPO {ppo:.0f}   FoRL-PPO (RC+LC, L=5) {forl:.0f}   ratio {ratio:.3f}")
    write_json_atomic(
        a.out,
        {
            "rates": rates,
            "median_ppo": ppo,
            "median_forl": forl,
            "ratio": ratio,
            "steps_per_round": a.steps,
            "rounds": a.rounds,
            "cpu_count": os.cpu_count(),
            "load_avg_at_end": os.getloadavg(),
            "python": platform.python_version(),
            "torch": th.__version__,
            "argv": sys.argv,
        },
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
