"""Learning check on a third-party cooperative PettingZoo env: FoRL (RC+LC) against PPO over seeds.

The env is not one of ours: by default PettingZoo SISL's ``pursuit_v6`` at a size where PPO's
training return improves on 2 cores (2 pursuers, 2 random evaders, 8×8 grid, a catch needs 1
pursuer, 100-step episodes) with a 15×15 view that covers the grid (with the 5×5 view the
sampled policy learned but the deterministic one got stuck where no evader was in sight, and beat
random on 1 of 3 seeds), loaded by import path exactly as a user's env would be. (mpe2's
``simple_spread_v4`` did not learn at 300k agent-steps here: PPO −26 → −20 per agent-episode
against a uniform random policy's −19.4; pursuit at its default size did not learn at 28k steps.)
All agents share one policy (parameter sharing). For each seed and method the script trains,
evaluates the deterministic and the sampled policy (r_env, IF(h)), measures the executed
action's entropy (a collapsed policy forecasts itself trivially: IF is only meaningful beside a
non-zero entropy), records a probe dataset and trains SAP(h) on it. ``--methods rc lc`` run the
ablations (κ only, λ only).

κ is set by the library's rule (:func:`forl_ma.forl.kappa.suggest_kappa`) on the random
policy's return spread (:func:`~forl_ma.forl.kappa.random_return_scale`, ``--kappa-scale``):
the largest possible forecast penalty of an episode is ``--kappa-share`` of the spread of random
episode returns. The mean-|r_env| scale (``--kappa-scale abs-reward``, share 0.2: κ = 0.005)
counted pursuit's constant −0.1 per step, made a random policy pay −1.55 r_pred per episode
against PPO's whole training gain of ≈ 2.5, and RC+LC collapsed onto one action on 2 of 3 seeds.

"Keeps ≥ 90 % of PPO's return" on an env whose returns are negative is measured against the
random policy: (r_FoRL − r_random) / (r_PPO − r_random) ≥ 0.9.

    python benchmarks/third_party_learning.py                  # 3 seeds, 200k agent-steps each
    python benchmarks/third_party_learning.py --quick          # smoke run (seconds)
    # seeds in parallel processes, then one table:
    for s in 0 1 2; do for m in ppo rc+lc; do
      nice -n 10 python benchmarks/third_party_learning.py --seeds $s --methods $m --out results/tp/$m-s$s &
    done; done; wait
    python benchmarks/third_party_learning.py --combine results/tp/*-s* --out results/tp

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
from forl_ma.forl.kappa import random_return_scale, random_reward_scale, suggest_kappa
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


#: a pursuit size at which PPO's training return improves within 200k agent-steps on 2 cores (measured:
#: −9.9 → −6.4 … −8.1 with sampled actions; the deterministic policy beat the random one's −9.56 on 1 of 3 seeds)
PURSUIT_SMALL = {
    "n_pursuers": 2,
    "n_evaders": 2,
    "x_size": 8,
    "y_size": 8,
    "max_cycles": 100,
    "obs_range": 5,
    "n_catch": 1,
}
#: the same pursuit with a view (15×15) that covers the whole 8×8 grid from any cell: an evader is
#: always in sight, so the deterministic policy does not get stuck where nothing is visible (the
#: small view's deterministic policy did, while its sampled actions kept learning)
PURSUIT_FULL_VIEW = {**PURSUIT_SMALL, "obs_range": 15}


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
    shape = model.observation_space.shape
    if shape and obs_batch.ndim == 2 and obs_batch.shape[1] == int(np.prod(shape)):
        obs_batch = obs_batch.reshape((-1, *shape))  # datasets store flat rows; the policy wants its own shape
    with th.no_grad():
        obs_t, _ = policy.obs_to_tensor(obs_batch)
        dist = policy.get_distribution(obs_t).distribution
        head = dist[0] if isinstance(dist, list) else dist
        return float(head.entropy().mean())


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--env", default="pettingzoo.sisl.pursuit_v6")
    p.add_argument("--env-kwargs", type=json.loads, default=PURSUIT_FULL_VIEW)
    p.add_argument("--timesteps", type=int, default=200_000, help="agent-steps per run")
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    p.add_argument("--horizon", type=int, default=5)
    p.add_argument("--kappa", type=float, default=None, help="default: suggest_kappa(share=--kappa-share)")
    p.add_argument("--kappa-share", type=float, default=0.5)
    p.add_argument(
        "--kappa-scale",
        choices=["return-spread", "abs-reward"],
        default="return-spread",
        help="reward scale for suggest_kappa: random_return_scale (offset-free) or random_reward_scale",
    )
    p.add_argument("--lam", type=float, default=0.5)
    p.add_argument(
        "--methods",
        nargs="+",
        default=["ppo", "rc+lc"],
        choices=["ppo", "rc", "lc", "rc+lc"],
        help="rc: κ only (λ = 0); lc: λ only (κ = 0); rc+lc: both",
    )
    p.add_argument("--n-envs", type=int, default=4)
    p.add_argument("--eval-episodes", type=int, default=20)
    p.add_argument("--probe-steps", type=int, nargs=3, default=[20_000, 5_000, 5_000], metavar=("TRAIN", "VAL", "TEST"))
    p.add_argument("--sap-epochs", type=int, default=20)
    p.add_argument("--quick", action="store_true", help="smoke run: 1 seed, tiny budgets")
    p.add_argument("--out", default="results/third_party")
    p.add_argument(
        "--combine",
        nargs="+",
        default=None,
        metavar="DIR",
        help="only merge the rows of earlier runs' --out folders into one table in --out",
    )
    a = p.parse_args(argv)
    if a.combine:
        return combine([Path(d) for d in a.combine], Path(a.out))
    if a.quick:
        a.timesteps, a.seeds, a.eval_episodes, a.probe_steps, a.sap_epochs = 2048, [0], 2, [600, 200, 200], 1
    out = Path(a.out)
    th.set_num_threads(1)
    raw = ImportedEnv(a.env, a.env_kwargs)
    if a.kappa_scale == "return-spread":
        r_scale = random_return_scale(raw, episodes=100, seed=0)
    else:
        r_scale = random_reward_scale(raw, steps=2000, seed=0)
    kappa = a.kappa if a.kappa is not None else suggest_kappa(r_scale, a.horizon, share=a.kappa_share)
    random_eval = evaluate_policy(random_controllers, raw, episodes=a.eval_episodes, seed=10_000)
    print(
        f"{a.env}: random policy r_env {random_eval['r_env_mean']:.2f}; reward scale "
        f"{r_scale:.4f} ({a.kappa_scale}) -> kappa {kappa:.4f} (share {a.kappa_share}, L={a.horizon})",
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
        for method in a.methods:
            method_kappa = 0.0 if method == "lc" else kappa
            method_lam = 0.0 if method == "rc" else a.lam
            forl = dict(horizon=a.horizon, kappa=method_kappa) if method != "ppo" else None
            factory = ImportedEnv(a.env, a.env_kwargs, forl)
            venv = ParallelVecEnv([factory] * a.n_envs, subprocess=False)
            venv.seed(seed)
            if forl:
                model = FoRLPPO("MlpPolicy", venv, horizon=a.horizon, lam=method_lam, seed=seed, **algo)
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
            ev_sampled = evaluate_policy(model, factory, episodes=a.eval_episodes, deterministic=False, seed=10_000)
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
                "kappa": method_kappa if forl else 0.0,
                "lam": method_lam if forl else 0.0,
                "r_env": ev["r_env_mean"],
                "r_env_std_episodes": ev["r_env_std"],
                "r_env_sampled": ev_sampled["r_env_mean"],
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
            "kappa_scale": a.kappa_scale,
            "horizon": a.horizon,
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


def combine(folders: list[Path], out: Path) -> int:
    """Merge ``rows.json`` of several runs (e.g. one per seed) into one table and summary."""
    metas = [json.loads((f / "summary.json").read_text()) for f in folders]
    rows = [row for f in folders for row in json.loads((f / "rows.json").read_text())]
    keys = ("env", "env_kwargs", "timesteps", "kappa", "lam")
    if any(any(m[k] != metas[0][k] for k in keys) for m in metas):
        raise SystemExit(f"the folders were run with different settings ({', '.join(keys)} must agree)")
    horizon = int(metas[0].get("horizon", 5))
    summary = summarise(rows, horizon, metas[0]["random_r_env"])
    write_csv_atomic(out / "table.csv", rows)
    write_json_atomic(
        out / "summary.json",
        {
            **metas[0],
            "seeds": sorted({r["seed"] for r in rows}),
            "summary": summary,
            "combined_from": [str(f) for f in folders],
        },
    )
    print(format_summary(summary, horizon))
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
