"""Cost of the FoRL wrapper per agent-step, on a one-agent toy env that does no work.

The toy env returns a fixed Box(8) observation for Discrete(4) actions; the wrapper (L = 5,
κ = 0.05, feedback on) adds validation, the RC ledger, the infos and the feedback encoding.
Prints µs per step of the bare toy env and of the wrapped one; their difference is what the
wrapper adds to every agent-step of training.

    python benchmarks/wrapper_step.py --steps 20000 --rounds 3
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from forl_ma.forl import FoRLWrapper
from forl_ma.testing.toy_envs import ConstantEnv


def time_steps(env, actions: np.ndarray, forl: bool) -> float:
    """µs per step over ``len(actions)`` steps."""
    env.reset(seed=0)
    t0 = time.perf_counter()
    for row in actions:
        env.step({"agent_0": row if forl else int(row[0])})
    return (time.perf_counter() - t0) / len(actions) * 1e6


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--steps", type=int, default=20000)
    p.add_argument("--rounds", type=int, default=3)
    a = p.parse_args(argv)
    actions = np.random.default_rng(0).integers(0, 4, size=(a.steps, 5))
    bare, wrapped = [], []
    for _ in range(a.rounds):
        bare.append(time_steps(ConstantEnv(), actions, forl=False))
        wrapped.append(time_steps(FoRLWrapper(ConstantEnv(), horizon=5, kappa=0.05), actions, forl=True))
    b, w = statistics.median(bare), statistics.median(wrapped)
    print(f"toy env {b:.1f} µs/step   FoRL-wrapped (L=5) {w:.1f} µs/step   wrapper adds {w - b:.1f} µs per agent-step")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
