"""What masked training costs per step, on envs that report no masks (lunarlander_v0 and
intersection_v0 with its default timings), as ratios measured in one run, contenders alternated.

Contenders per env (FoRL-PPO, L = 3, and plain PPO):

- ``before``: FoRL-PPO with the unmasked forecast buffer (what it was before masks existed);
  plain PPO: SB3's ``PPO``;
- ``default``: what the trainer builds now on an env without masks (FoRL-PPO: the maskable
  buffer, SB3's rollout loop; plain PPO: SB3's ``PPO``, unchanged);
- ``always masked``: masks forced on with all ones (sb3-contrib's masked rollout loop, masks
  stored and applied in the update; plain PPO: ``MaskablePPO``) — the cost of using the masked
  learners on every env.

    nice -n 10 python benchmarks/masking_cost.py [--repeats 2]

Prints steps/s of each and the ratio to ``before``, with the 1-minute load average.
"""

from __future__ import annotations

import argparse
import os
import time
from typing import Any

import numpy as np
from sb3_contrib import MaskablePPO
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecEnvWrapper

from forl_ma.agents.forecast_buffer import ForecastRolloutBuffer
from forl_ma.agents.forl_ppo import FoRLPPO
from forl_ma.agents.masking import MASKS_METHOD, mask_size
from forl_ma.agents.vec_env import ParallelVecEnv
from forl_ma.envs.spec import EnvSpec, build_env
from forl_ma.forl.spec import ForecastSpec


class AllOnesMasks(VecEnvWrapper):
    """Answers ``action_masks`` with all ones (every action allowed), as a masked env would."""

    def __init__(self, venv):
        super().__init__(venv)
        self._ones = np.ones((venv.num_envs, int(mask_size(venv.action_space))), dtype=bool)

    def reset(self):
        return self.venv.reset()

    def step_wait(self):
        return self.venv.step_wait()

    def has_attr(self, attr_name: str) -> bool:
        return attr_name == MASKS_METHOD or self.venv.has_attr(attr_name)

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        if attr_name == MASKS_METHOD:
            return [None] * self.num_envs
        return self.venv.get_attr(attr_name, indices)

    def env_method(self, method_name: str, *args, indices=None, **kwargs) -> list[Any]:
        if method_name == MASKS_METHOD:
            return list(self._ones)
        return self.venv.env_method(method_name, *args, indices=indices, **kwargs)


ENVS = {
    "lunarlander_v0": dict(kwargs={}, n_envs=4, subprocess=False, steps=2048, n_steps=128),
    "intersection_v0": dict(kwargs={"episode_seconds": 300}, n_envs=1, subprocess=True, steps=512, n_steps=128),
}


def _venv(name: str, forl: bool) -> ParallelVecEnv:
    cfg = ENVS[name]
    spec = EnvSpec(name, kwargs=cfg["kwargs"], forecast=ForecastSpec(horizon=3) if forl else None)
    make = lambda: build_env(spec)  # noqa: E731 - a factory per copy
    return ParallelVecEnv([make] * cfg["n_envs"], subprocess=cfg["subprocess"])


def _time(name: str, contender: str, forl: bool) -> float:
    cfg = ENVS[name]
    venv = _venv(name, forl)
    env = AllOnesMasks(venv) if contender == "always masked" else venv
    kwargs: dict = dict(n_steps=cfg["n_steps"], batch_size=64, n_epochs=4, seed=0)
    if forl:
        if contender == "before":
            kwargs["rollout_buffer_class"] = ForecastRolloutBuffer
        model = FoRLPPO("MlpPolicy", env, horizon=3, lam=0.5, **kwargs)
    else:
        model = (MaskablePPO if contender == "always masked" else PPO)("MlpPolicy", env, **kwargs)
    try:
        model.learn(cfg["n_steps"] * venv.num_envs)  # warm-up rollout (worker start, first update)
        t0 = time.perf_counter()
        model.learn(cfg["steps"], reset_num_timesteps=False)
        return cfg["steps"] / (time.perf_counter() - t0)
    finally:
        venv.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--envs", nargs="*", default=list(ENVS))
    parser.add_argument("--scale", type=float, default=1.0, help="timed steps × this (e.g. 0.5 on a loaded machine)")
    args = parser.parse_args()
    for cfg in ENVS.values():
        cfg["steps"] = max(cfg["n_steps"], int(cfg["steps"] * args.scale))
    contenders = ("before", "default", "always masked")
    for name in args.envs:
        for forl in (True, False):
            rates: dict[str, list[float]] = {c: [] for c in contenders}
            for _ in range(args.repeats):
                for c in contenders:
                    rates[c].append(_time(name, c, forl))
            base = float(np.mean(rates["before"]))
            learner = "FoRL-PPO L=3" if forl else "PPO"
            for c in contenders:
                r = float(np.mean(rates[c]))
                print(
                    f"{name:<16} {learner:<13} {c:<14} {r:8.0f} steps/s  ratio to before {r / base:5.3f}  "
                    f"(load {os.getloadavg()[0]:.1f})",
                    flush=True,
                )


if __name__ == "__main__":
    main()
