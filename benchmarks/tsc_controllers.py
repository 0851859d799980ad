"""Scripted controllers and trained agents on ``intersection_v0`` (issue 3's comparison table).

Evaluates fixed-time, SUMO-actuated, max-pressure and greedy longest-queue control, plus any
run folders given with ``--runs``, over the same evaluation episodes (seeds ``--seed``, +1, …,
``--episode-seconds`` (default the paper's full 3600 s) of the paper's demand, trained runs
included whatever episode length they trained on), and prints mean waiting time per vehicle [s],
total CO2 [kg], stops per vehicle and throughput (mean ± std over episodes).

    python benchmarks/tsc_controllers.py --episodes 5 --runs results/tsc_ppo/ppo_s0

Writes ``results/tsc_controllers/table.{csv,json}``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from forl_ma.envs.spec import EnvSpec, build_env
from forl_ma.envs.tsc.controllers import ActuatedController, make_controllers
from forl_ma.runs.evaluation import evaluate_policy
from forl_ma.runs.training import load_run
from forl_ma.utils import write_csv_atomic, write_json_atomic

METRICS = ("mean_waiting_time_s", "total_co2_kg", "stops_per_vehicle", "throughput", "teleports")
CONTROLLERS = ("fixed_time", "actuated", "max_pressure", "greedy")


def controller_row(kind: str, env_name: str, env_kwargs: dict, episodes: int, seed: int) -> dict:
    kwargs = dict(env_kwargs)
    if kind == "actuated":
        probe = build_env(EnvSpec(env_name, kwargs=env_kwargs))
        agents = list(probe.possible_agents)
        probe.close()
        kwargs.update(ActuatedController.env_kwargs(*agents))
    result = evaluate_policy(
        lambda env: make_controllers(env.unwrapped, kind),
        EnvSpec(env_name, kwargs=kwargs),
        episodes=episodes,
        seed=seed,
    )
    return summarise(kind, result)


def summarise(name: str, result: dict) -> dict:
    row: dict = {"agent": name, "episodes": result["episodes"], "r_env": result["r_env_mean"]}
    for key in METRICS:
        values = [np.mean([agent_m[key] for agent_m in ep.values()]) for ep in result["episode_metrics"]]
        row[key] = float(np.mean(values))
        row[f"{key}_std"] = float(np.std(values))
    return row


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--env", default="intersection_v0")
    p.add_argument("--episodes", type=int, default=5)
    p.add_argument("--seed", type=int, default=100)
    p.add_argument("--runs", nargs="*", default=[], help="run folders of trained agents to add")
    p.add_argument("--controllers", nargs="*", default=list(CONTROLLERS))
    p.add_argument(
        "--episode-seconds",
        type=int,
        default=3600,
        help="episode length [s] for every row, trained runs included (whatever they trained on)",
    )
    p.add_argument("--out", default="results/tsc_controllers")
    a = p.parse_args(argv)
    rows = []
    for kind in a.controllers:
        t0 = time.time()
        rows.append(controller_row(kind, a.env, {"episode_seconds": a.episode_seconds}, a.episodes, a.seed))
        print(f"{kind:<14} done in {time.time() - t0:.0f} s", flush=True)
    for run in a.runs:
        config, model = load_run(run)
        if config.env.kwargs.get("episode_seconds", a.episode_seconds) != a.episode_seconds:
            print(
                f"{Path(run).name}: trained on {config.env.kwargs['episode_seconds']} s episodes, "
                f"evaluated on {a.episode_seconds} s like the controllers",
                flush=True,
            )
        env = config.env.replace(kwargs={"episode_seconds": a.episode_seconds})  # the controllers' episodes
        result = evaluate_policy(model, env, episodes=a.episodes, seed=a.seed)
        row = summarise(Path(run).name, result)
        row["IF"] = result.get("IF")
        rows.append(row)
        print(f"{Path(run).name:<14} done", flush=True)
    print(f"\n{a.env}, {a.episodes} episodes (seeds {a.seed}..{a.seed + a.episodes - 1})")
    print(f"{'agent':<16} {'wait [s]':>14} {'CO2 [kg]':>12} {'stops/veh':>10} {'throughput':>11}")
    for r in rows:
        print(
            f"{r['agent']:<16} {r['mean_waiting_time_s']:7.1f} ± {r['mean_waiting_time_s_std']:4.1f} "
            f"{r['total_co2_kg']:12.1f} {r['stops_per_vehicle']:10.2f} {r['throughput']:11.0f}"
        )
    write_csv_atomic(Path(a.out) / "table.csv", [{k: v for k, v in r.items() if k != "IF"} for r in rows])
    write_json_atomic(Path(a.out) / "table.json", {"rows": rows, "argv": sys.argv})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
