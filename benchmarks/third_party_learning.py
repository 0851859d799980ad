"""Learning check on a third-party cooperative PettingZoo env: FoRL (RC+LC) against PPO over seeds.

The env is not one of ours: by default mpe2's ``simple_spread_v4`` (3 agents cover 3 landmarks,
discrete actions, 25-step episodes), loaded by import path exactly as a user's env would be.
All agents share one policy (parameter sharing). For each seed and method the script trains,
evaluates the deterministic policy (r_env, IF(h)), measures the executed action's entropy (a
collapsed policy forecasts itself trivially: IF is only meaningful beside a non-zero entropy),
records a probe dataset and trains SAP(h) on it.

κ is set by the library's rule (:func:`forl_ma.forl.kappa.suggest_kappa`): the largest possible
forecast penalty per step, κ Σ_k β^{k−1}, is a fixed share of the env's mean |r_env| per agent
step under a random policy — so κ follows the env's own reward scale.

"Keeps ≥ 90 % of PPO's return" on an env whose returns are negative is measured against the
random policy: (r_FoRL − r_random) / (r_PPO − r_random) ≥ 0.9.

    python benchmarks/third_party_learning.py                  # 3 seeds, 300k agent-steps each
    python benchmarks/third_party_learning.py --quick          # smoke run (seconds)

Prints a markdown table (mean ± std over seeds) and writes ``results/third_party/`` (per-run
JSON rows, ``table.csv``, ``summary.json``).
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np
import torch as th
from stable_baselines3 import PPO

from forl_ma.agents.forl_ppo import FoRLPPO
from forl_ma.agents.vec_env import ParallelVecEnv
from forl_ma.forl import FoRLWrapper
from forl_ma.forl.kappa import random_reward_scale, suggest_kappa
from forl_ma.probes.recording import record_dataset
from forl_ma.probes.report import ProbeConfig, probe_dataset
from forl_ma.probes.transformer import TransformerConfig
from forl_ma.runs.callbacks import ForecastMetricsCallback
from forl_ma.runs.evaluation import evaluate_policy
from forl_ma.utils import write_csv_atomic, write_json_atomic


class ImportedEnv:
    """Picklable zero-argument builder of ``module.parallel_env(**kwargs)``, FoRL-wrapped if asked."""

    def __init__(self, module: str, kwargs: dict, forl: dict | None = None):
        self.module, self.kwargs, self.forl = module, kwargs, forl

    def __call__(self):
        env = importlib.import_module(self.module).parallel_env(**self.kwargs)
        return FoRLWrapper(env, **self.forl) if self.forl else env


def random_controllers(env):
    """Uniformly random, seeded controllers for every agent (the reference for relative returns)."""

    class Random:
        def __init__(self, space):
            self.space = space
            self.space.seed(0)

        def act(self, obs, info):
            return self.space.sample()

    return {a: Random(env.action_space(a)) for a in env.possible_agents}


def executed_entropy(model, obs_batch: np.ndarray) -> float:
    """Mean entropy [nats] of the executed action's distribution over ``obs_batch`` (head 0)."""
    policy = model.policy
    with th.no_grad():
        obs_t, _ = policy.obs_to_tensor(obs_batch)
        dist = policy.get_distribution(obs_t).distribution
        head = dist[0] if isinstance(dist, list) else dist
        return float(head.entropy().mean())


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--env", default="mpe2.simple_spread_v4")
    p.add_argument("--env-kwargs", type=json.loads, default={"max_cycles": 25, "continuous_actions": False})
    p.add_argument("--timesteps", type=int, default=300_000, help="agent-steps per run")
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    p.add_argument("--horizon", type=int, default=5)
    p.add_argument("--kappa", type=float, default=None, help="default: suggest_kappa(share=--kappa-share)")
    p.add_argument("--kappa-share", type=float, default=0.2)
    p.add_argument("--lam", type=float, default=0.5)
    p.add_argument("--n-envs", type=int, default=4)
    p.add_argument("--eval-episodes", type=int, default=20)
    p.add_argument("--probe-steps", type=int, nargs=3, default=[20_000, 5_000, 5_000], metavar=("TRAIN", "VAL", "TEST"))
    p.add_argument("--sap-epochs", type=int, default=20)
    p.add_argument("--quick", action="store_true", help="smoke run: 1 seed, tiny budgets")
    p.add_argument("--out", default="results/third_party")
    a = p.parse_args(argv)
    if a.quick:
        a.timesteps, a.seeds, a.eval_episodes, a.probe_steps, a.sap_epochs = 2048, [0], 2, [600, 200, 200], 1
    out = Path(a.out)
    th.set_num_threads(1)
    raw = ImportedEnv(a.env, a.env_kwargs)
    r_scale = random_reward_scale(raw, steps=2000, seed=0)
    kappa = a.kappa if a.kappa is not None else suggest_kappa(r_scale, a.horizon, share=a.kappa_share)
    random_eval = evaluate_policy(random_controllers, raw, episodes=a.eval_episodes, seed=10_000)
    print(
        f"{a.env}: random policy r_env {random_eval['r_env_mean']:.2f}; mean |r_env| per agent-step "
        f"{r_scale:.3f} -> kappa {kappa:.4f} (share {a.kappa_share}, L={a.horizon})",
        flush=True,
    )
    algo = dict(
        n_steps=256,
        batch_size=256,
        n_epochs=10,
        gamma=0.99,
        gae_lambda=0.95,
        ent_coef=0.01,
        learning_rate=3e-4,
        policy_kwargs=dict(net_arch=[64, 64]),
    )
    rows = []
    for seed in a.seeds:
        for method in ("ppo", "rc+lc"):
            forl = dict(horizon=a.horizon, kappa=kappa) if method != "ppo" else None
            factory = ImportedEnv(a.env, a.env_kwargs, forl)
            venv = ParallelVecEnv([factory] * a.n_envs, subprocess=False)
            venv.seed(seed)
            if forl:
                model = FoRLPPO("MlpPolicy", venv, horizon=a.horizon, lam=a.lam, seed=seed, **algo)
            else:
                model = PPO("MlpPolicy", venv, seed=seed, **algo)
            callback = ForecastMetricsCallback(
                out / "runs" / f"{method}_s{seed}", print_every_s=60.0, total_timesteps=a.timesteps
            )
            t0 = time.time()
            model.learn(a.timesteps, callback=callback)
            wall = time.time() - t0
            venv.close()
            ev = evaluate_policy(model, factory, episodes=a.eval_episodes, seed=10_000)
            env = factory()
            ds = record_dataset(
                env, {ag: model for ag in env.possible_agents}, *a.probe_steps, seed=20_000, progress=False
            )
            env.close()
            report = probe_dataset(
                ds,
                None,
                ProbeConfig(
                    horizons=(2, a.horizon),
                    sap_is=False,
                    wmu=False,
                    q=False,
                    model=TransformerConfig(max_epochs=a.sap_epochs, seed=seed),
                ),
            )
            sap = {h: float(np.mean([r["SAP"][h] for r in report["rows"]])) for h in (2, a.horizon)}
            tests = [ds.get("test", ag) for ag in ds.agents]
            obs = np.concatenate([t.policy_obs if t.policy_obs is not None else t.obs for t in tests])[:2000]
            row = {
                "method": method,
                "seed": seed,
                "kappa": kappa if forl else 0.0,
                "r_env": ev["r_env_mean"],
                "r_env_std_episodes": ev["r_env_std"],
                "IF_2": ev.get("IF", {}).get(2),
                f"IF_{a.horizon}": ev.get("IF", {}).get(a.horizon),
                "SAP_2": sap[2],
                f"SAP_{a.horizon}": sap[a.horizon],
                "entropy_executed": executed_entropy(model, obs),
                "steps_per_s": round(model.num_timesteps / wall, 1),
                "train_wall_s": round(wall, 1),
            }
            rows.append(row)
            write_json_atomic(out / "rows.json", rows)
            print(json.dumps(row), flush=True)
    write_csv_atomic(out / "table.csv", rows)
    summary = summarise(rows, a.horizon, random_eval["r_env_mean"])
    write_json_atomic(
        out / "summary.json",
        {
            "env": a.env,
            "env_kwargs": a.env_kwargs,
            "timesteps": a.timesteps,
            "seeds": a.seeds,
            "kappa": kappa,
            "kappa_share": a.kappa_share,
            "random_r_env": random_eval["r_env_mean"],
            "reward_scale": r_scale,
            "lam": a.lam,
            "summary": summary,
            "argv": sys.argv,
            "load_avg_at_end": os.getloadavg(),
            "python": platform.python_version(),
            "torch": th.__version__,
        },
    )
    print(format_summary(summary, a.horizon))
    return 0


def summarise(rows: list[dict], L: int, random_r: float) -> dict:
    """Mean and std over seeds per method, and FoRL's return relative to PPO's above random."""
    keys = ("r_env", "IF_2", f"IF_{L}", "SAP_2", f"SAP_{L}", "entropy_executed", "steps_per_s")
    out: dict = {}
    for method in sorted({r["method"] for r in rows}):
        rs = [r for r in rows if r["method"] == method]
        out[method] = {
            k: (float(np.mean([r[k] for r in rs])), float(np.std([r[k] for r in rs])))
            for k in keys
            if all(r.get(k) is not None for r in rs)
        }
        out[method]["n"] = len(rs)
    if "ppo" in out and "rc+lc" in out:
        gain_ppo = out["ppo"]["r_env"][0] - random_r
        out["relative_return"] = (out["rc+lc"]["r_env"][0] - random_r) / gain_ppo if gain_ppo else float("nan")
    return out


def format_summary(summary: dict, L: int) -> str:
    cols = ["r_env", "IF_2", f"IF_{L}", "SAP_2", f"SAP_{L}", "entropy_executed", "steps_per_s"]
    lines = ["| method | " + " | ".join(cols) + " |", "|---" * (len(cols) + 1) + "|"]
    for method, vals in summary.items():
        if not isinstance(vals, dict):
            continue
        cells = [f"{vals[c][0]:.3f} ± {vals[c][1]:.3f}" if c in vals else "/" for c in cols]
        lines.append(f"| {method} (n={vals['n']}) | " + " | ".join(cells) + " |")
    if "relative_return" in summary:
        lines.append(f"\nFoRL return relative to PPO (above random): {100 * summary['relative_return']:.1f} %")
    return "\n".join(lines)


if __name__ == "__main__":
    raise SystemExit(main())
