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
from gymnasium import spaces
from pettingzoo.utils.env import ParallelEnv

from forl_ma.forl import FoRLWrapper


class ToyEnv(ParallelEnv):
    """One agent, constant observation and reward, never ends."""

    metadata = {"name": "toy_v0"}
    possible_agents = ["agent_0"]

    def __init__(self):
        self.render_mode = None
        self._obs_space = spaces.Box(-1.0, 1.0, (8,), np.float32)
        self._act_space = spaces.Discrete(4)
        self._obs = np.zeros(8, np.float32)

    def observation_space(self, agent):
        return self._obs_space

    def action_space(self, agent):
        return self._act_space

    def reset(self, seed=None, options=None):
        self.agents = list(self.possible_agents)
        return {"agent_0": self._obs}, {"agent_0": {}}

    def step(self, actions):
        return {"agent_0": self._obs}, {"agent_0": 0.1}, {"agent_0": False}, {"agent_0": False}, {"agent_0": {}}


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
        bare.append(time_steps(ToyEnv(), actions, forl=False))
        wrapped.append(time_steps(FoRLWrapper(ToyEnv(), horizon=5, kappa=0.05), actions, forl=True))
    b, w = statistics.median(bare), statistics.median(wrapped)
    print(f"toy env {b:.1f} µs/step   FoRL-wrapped (L=5) {w:.1f} µs/step   wrapper adds {w - b:.1f} µs per agent-step")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
