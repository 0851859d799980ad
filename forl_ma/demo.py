"""The README's main job (``make demo`` → ``forl-ma demo``).

On LunarLander: trains plain PPO and FoRL (RC+LC, L=5) for the same short budget and seed,
evaluates both deterministically and prints r_env and IF(h) side by side, writing
``results/demo/summary.json`` and the two run folders. It takes a few minutes on 2 cores; the
paper-scale comparison is ``benchmarks/lunarlander_frontier.py``.
"""

from __future__ import annotations

import shutil
import time
from pathlib import Path

from forl_ma.agents.evaluation import evaluate_policy
from forl_ma.agents.training import EnvFactory, TrainConfig, load_run, train
from forl_ma.utils import write_json_atomic

DEMO_TIMESTEPS = 150_000
DEMO_EPISODES = 10


def run_demo(args) -> int:
    out = Path(args.out)
    timesteps = args.timesteps or DEMO_TIMESTEPS
    configs = {
        "ppo": TrainConfig(env="lunarlander_v0", method="ppo", timesteps=timesteps, seed=0),
        "forl_rc+lc_L5": TrainConfig(env="lunarlander_v0", method="rc+lc", horizon=5, kappa=0.05, lam=0.5,
                                     timesteps=timesteps, seed=0),
    }
    rows = {}
    for name, cfg in configs.items():
        run_dir = out / name
        if run_dir.exists():
            shutil.rmtree(run_dir)
        print(f"== training {name} for {timesteps:,} steps", flush=True)
        t0 = time.time()
        train(cfg, run_dir, print_every_s=15)
        config, model = load_run(run_dir)
        res = evaluate_policy(model, EnvFactory.from_config(config), episodes=DEMO_EPISODES, seed=10_000)
        rows[name] = {"r_env": res["r_env_mean"], "r_env_std": res["r_env_std"], "IF": res.get("IF", {}),
                      "train_s": round(time.time() - t0, 1)}
    print("\nagent            r_env (±std)       IF(2)   IF(5)")
    for name, r in rows.items():
        if_ = r["IF"]
        f = lambda h: f"{100 * if_[h]:.1f}%" if h in if_ else "  -  "
        print(f"{name:<16} {r['r_env']:8.1f} ± {r['r_env_std']:6.1f}   {f(2):>6}  {f(5):>6}")
    write_json_atomic(out / "summary.json", {"timesteps": timesteps, "episodes": DEMO_EPISODES, "agents": rows})
    print(f"\nwritten to {out / 'summary.json'}")
    return 0
