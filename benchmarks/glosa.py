"""Table 4 of the paper at reduced scale on ``intersection_v0``: PPO and FoRL signals with and
without GLOSA, fine-tuned under GLOSA (FT), and the fixed-time light with no GLOSA, our GLOSA
and SUMO's own ``device.glosa``.

Rows (``--rows`` picks a subset):

=========================  ==========================================================
``ppo``                    PPO (method ``ppo``), no GLOSA
``ppo_glosa``              the same model, GLOSA on (the light announces its action: 3 s)
``ppo_glosa_ft``           PPO fine-tuned ``--ft-timesteps`` with GLOSA on
``forl5``                  FoRL (RC+LC) L=5, no GLOSA (IF(5) reported)
``forl5_glosa``            the same model, GLOSA on (15 s of forecast)
``forl5_glosa_ft``         FoRL L=5 fine-tuned with GLOSA on
``forl2_glosa_ft``         FoRL L=2, trained then fine-tuned with GLOSA on
``forl10_glosa_ft``        FoRL L=10, trained then fine-tuned with GLOSA on
``forl10_glosa_ft_conf``   the L=10 fine-tuned model, forecast steps delivered only up to the
                           first one the policy gives probability < ``--tau`` (the paper's
                           suggested remedy for wrong long-horizon advice)
``fixed``                  the network's fixed-time program run by SUMO (``sumo_programs=static``)
``fixed_glosa``            + our GLOSA (receivers read SUMO's static plan)
``fixed_sumo_glosa``       + SUMO's ``device.glosa`` (probability 1, same range / min speed)
``planL_glosa`` (L=1,2,5,10)  the fixed-time plan driven by ``FixedTimeController``
                           and announced L decisions ahead through the FoRL wrapper
                           (perfect forecasts, IF = 100 %) + GLOSA: the forecast-horizon
                           effect without learning
=========================  ==========================================================

Columns: mean waiting time per vehicle [s], total CO2 [kg] (SUMO's emissions device, HBEFA),
IF(L) [%] (share of decisions whose L announced actions were all executed), stops per
vehicle, mean travel time [s] (GLOSA trades waiting for slower driving), each the mean
(± std) over training seeds × evaluation episodes (rows without training: evaluation episodes
only). GLOSA: penetration 1, range 250 m, v_min 5 m/s, a_max 2 m/s², T_act 60 s, no latency (``--glosa`` JSON overrides).

Training uses the team's trainer (``TrainConfig`` / ``train``; 2 worker processes, one SUMO
each); episodes are shortened to ``--episode-seconds`` (default 1200 s of the paper's demand
profile) and rewards scaled by 0.01. Trained runs are cached under ``--out``/runs and
reused when present. Fine-tuning is ``forl_ma.agents.training.finetune`` (what ``forl-ma
finetune RUN --env-kwargs '{"glosa": {...}}'`` runs) once the env takes ``glosa=``; until then
the loaded model continues with SB3's ``set_env`` + ``learn`` on ``GlosaEnvFactory`` envs.

Full run (2 training seeds × 8 trainings of 30k / 15k steps = 360k steps, and 16 rows × 4 evaluation episodes of 1200 s; estimated 30-45 min on 2 idle cores from the measured
component speeds — intersection_v0 ≈ 340-430 decisions/s per process without GLOSA and
≈ 210-220 with GLOSA on every vehicle, under a load average of ~5 — not yet timed end to end)::

    python benchmarks/glosa.py --timesteps 30000 --ft-timesteps 15000 --seeds 0,1 --eval-episodes 4

One seed (``--seeds 0``) takes about half as long.

Smoke run (a few minutes)::

    python benchmarks/glosa.py --smoke

Writes ``table.csv``, ``episodes.csv``, ``results.json``, ``time_space_forl5.png`` and
``time_space_fixed.png`` under ``--out`` (default ``results/glosa``), atomically.
"""

from __future__ import annotations

import argparse
import inspect
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

from forl_ma.utils import write_csv_atomic, write_json_atomic

ROWS = ("ppo", "ppo_glosa", "ppo_glosa_ft", "forl5", "forl5_glosa", "forl5_glosa_ft", "forl2_glosa_ft",
        "forl10_glosa_ft", "forl10_glosa_ft_conf", "fixed", "fixed_glosa", "fixed_sumo_glosa", "plan1_glosa", "plan2_glosa", "plan5_glosa",
        "plan10_glosa")
LABELS = {
    "ppo": "PPO", "ppo_glosa": "PPO + GLOSA", "ppo_glosa_ft": "PPO + GLOSA + FT",
    "forl5": "FoRL IF L=5", "forl5_glosa": "FoRL L=5 + GLOSA", "forl5_glosa_ft": "FoRL L=5 + GLOSA + FT",
    "forl2_glosa_ft": "FoRL L=2 + GLOSA + FT", "forl10_glosa_ft": "FoRL L=10 + GLOSA + FT",
    "forl10_glosa_ft_conf": "FoRL L=10 + GLOSA + FT, conf. filter",
    "fixed": "fixed-time", "fixed_glosa": "fixed-time + GLOSA (ours)",
    "fixed_sumo_glosa": "fixed-time + SUMO device.glosa",
    "plan1_glosa": "fixed-time, L=1 announced + GLOSA", "plan2_glosa": "fixed-time, L=2 announced + GLOSA",
    "plan5_glosa": "fixed-time, L=5 announced + GLOSA", "plan10_glosa": "fixed-time, L=10 announced + GLOSA",
}
#: row → (base model or None for fixed-time, GLOSA on, fine-tuned)
SPEC = {
    "ppo": ("ppo", False, False), "ppo_glosa": ("ppo", True, False), "ppo_glosa_ft": ("ppo", True, True),
    "forl5": ("forl5", False, False), "forl5_glosa": ("forl5", True, False), "forl5_glosa_ft": ("forl5", True, True),
    "forl2_glosa_ft": ("forl2", True, True), "forl10_glosa_ft": ("forl10", True, True),
    "forl10_glosa_ft_conf": ("forl10", True, True),
    "fixed": (None, False, False), "fixed_glosa": (None, True, False), "fixed_sumo_glosa": (None, False, False),
    "plan1_glosa": ("plan1", True, False), "plan2_glosa": ("plan2", True, False), "plan5_glosa": ("plan5", True, False),
    "plan10_glosa": ("plan10", True, False),
}
HORIZON = {"ppo": 1, "forl2": 2, "forl5": 5, "forl10": 10, "plan1": 1, "plan2": 2, "plan5": 5, "plan10": 10}
TLS = "A0"
GLOSA_DEFAULTS = dict(penetration=1.0, range_m=250.0, v_min=5.0, a_max=2.0, horizon_s=60.0)


# ---------------------------------------------------------------- training
def train_kwargs(a) -> dict:
    return dict(episode_seconds=a.episode_seconds, reward_scale=0.01)


def algo_kwargs(a) -> dict:
    return dict(n_steps=a.n_steps, batch_size=128, n_epochs=5, gamma=0.99, learning_rate=3e-4)


def env_supports_glosa() -> bool:
    from forl_ma.envs.tsc.parallel_env import TSCParallelEnv

    return "glosa" in inspect.signature(TSCParallelEnv.__init__).parameters


def base_config(name: str, seed: int, a):
    from forl_ma.agents.training import TrainConfig

    forl = name != "ppo"
    return TrainConfig(env="intersection_v0", env_kwargs=train_kwargs(a), method="rc+lc" if forl else "ppo",
                       horizon=HORIZON[name], kappa=a.kappa, lam=a.lam, beta=a.beta, timesteps=a.timesteps,
                       seed=seed, n_envs=a.n_envs, subprocess=True, algo_kwargs=algo_kwargs(a))


def get_base(name: str, seed: int, a, log):
    from forl_ma.agents.training import load_run, train

    run_dir = Path(a.out) / "runs" / f"{name}_s{seed}"
    if not (run_dir / "model.zip").exists():
        t0 = time.time()
        train(base_config(name, seed, a), run_dir, progress_bar=False, print_every_s=60.0)
        log(f"trained {name} seed {seed} in {time.time() - t0:.0f} s")
    return load_run(run_dir)


def get_finetuned(name: str, seed: int, a, glosa: dict, log):
    from forl_ma.agents.training import load_run, save_model_atomic
    from forl_ma.agents.vec_env import ParallelVecEnv
    from forl_ma.glosa import GlosaEnvFactory

    ft_dir = Path(a.out) / "runs" / f"{name}_glosa_ft_s{seed}"
    if (ft_dir / "model.zip").exists():
        return load_run(ft_dir)
    config, model = get_base(name, seed, a, log)
    t0 = time.time()
    if env_supports_glosa():  # the env takes glosa=: the team's finetune (as `forl-ma finetune`)
        from forl_ma.agents.training import finetune

        finetune(Path(a.out) / "runs" / f"{name}_s{seed}", ft_dir, a.ft_timesteps, {"glosa": glosa},
                 progress_bar=False, print_every_s=60.0)
    else:
        forl = (dict(horizon=config.horizon, kappa=config.kappa, beta=config.beta, feedback=config.feedback)
                if config.forl else None)
        factory = GlosaEnvFactory(config.env, dict(config.env_kwargs), glosa, forl)
        vec = ParallelVecEnv([factory] * config.n_envs, subprocess=True)
        try:
            model.set_env(vec)
            model.learn(a.ft_timesteps, reset_num_timesteps=False, progress_bar=False)
        finally:
            vec.close()
        ft_dir.mkdir(parents=True, exist_ok=True)
        save_model_atomic(model, ft_dir / "model.zip")
        write_json_atomic(ft_dir / "config.json", {**config.to_dict(), "glosa_finetune": glosa,
                                                   "finetune_timesteps": a.ft_timesteps})
        write_json_atomic(ft_dir / "run.json", {"status": "completed", "command": sys.argv, "base": str(
            Path(a.out) / "runs" / f"{name}_s{seed}"), "wall_s": round(time.time() - t0, 1)})
    log(f"fine-tuned {name} seed {seed} under GLOSA in {time.time() - t0:.0f} s")
    return load_run(ft_dir)


# ---------------------------------------------------------------- evaluation
def eval_env(row: str, base: str | None, glosa_on: bool, a, glosa: dict):
    """(top env to step, raw env, GlosaSystem or None) for one evaluation."""
    from forl_ma.agents import FoRLWrapper
    from forl_ma.envs import intersection_v0
    from forl_ma.glosa import attach_glosa

    kw = dict(episode_seconds=a.episode_seconds, reward_scale=0.01, emissions_device=True)
    if base is None:
        kw["sumo_programs"] = {TLS: "static"}
    if row == "fixed_sumo_glosa":
        kw["sumo_args"] = ["--device.glosa.probability", "1", "--device.glosa.range", str(glosa["range_m"]),
                           "--device.glosa.min-speed", str(glosa["v_min"])]
    raw = intersection_v0.parallel_env(**kw)
    system = attach_glosa(raw, glosa) if glosa_on else None
    top = raw
    if base is not None and base != "ppo":
        top = FoRLWrapper(raw, horizon=HORIZON[base], kappa=a.kappa, beta=a.beta,
                          channel=raw.forecast_channel if system is not None else None, step_length=raw.delta_t)
    return top, raw, system


def evaluate_row(row: str, model, a, glosa: dict, seed: int, recorder_window=None):
    """Per-episode metrics of one row (episodes reset with ``a.eval_seed + i``)."""
    from forl_ma.glosa import TrajectoryRecorder

    from forl_ma.agents.evaluation import announced_probabilities

    base, glosa_on, _ = SPEC[row]
    if row.endswith("_conf"):
        glosa = {**glosa, "confidence_tau": a.tau}
    top, raw, system = eval_env(row, base, glosa_on, a, glosa)
    publish_probs = system is not None and base is not None and base.startswith("forl")
    L = HORIZON.get(base, 1) if base else 1
    recorder = None
    if recorder_window is not None:
        recorder = raw.add_step_listener(TrajectoryRecorder(TLS, range_m=glosa["range_m"], glosa=system))
    out = []
    try:
        for ep in range(a.eval_episodes):
            if recorder is not None and ep == 1:
                raw.remove_step_listener(recorder)  # plot the first episode only
            obs, infos = top.reset(seed=a.eval_seed + ep)
            hits, n_hits = 0.0, 0
            t0 = time.time()
            while top.agents:
                if base is not None and base.startswith("plan"):  # announce the plan's next L decisions
                    t = infos[TLS]["sim_time"]
                    act = np.array([raw.signals[TLS].fixed_time_green(t + raw.delta_t * k) for k in range(L)])
                elif model is None:
                    act = infos[TLS]["green_phase"]  # ignored: SUMO runs the light
                else:
                    batch = np.asarray(obs[TLS])[None]
                    acts = model.predict(batch, deterministic=True)[0]
                    act = acts[0]
                    if publish_probs:  # the policy's probability of each announced action
                        probs = announced_probabilities(model, batch, np.asarray(acts).reshape(1, -1))
                        if probs is not None:
                            top.set_forecast_probabilities(TLS, probs[0])
                obs, _, _, _, infos = top.step({TLS: act})
                h = infos[TLS].get("forecast_hits", {})
                if L in h:
                    hits += float(h[L])
                    n_hits += 1
            m = dict(raw.episode_metrics)
            rec = {"row": row, "train_seed": seed, "episode": ep, "env_seed": a.eval_seed + ep,
                   "mean_waiting_time_s": m["mean_waiting_time_s"], "total_co2_kg": m["total_co2_kg"],
                   "stops_per_vehicle": m["stops_per_vehicle"], "mean_travel_time_s": m["mean_travel_time_s"],
                   "mean_time_loss_s": m["mean_time_loss_s"], "vehicles": m["vehicles"],
                   "throughput": m["throughput"], "IF_L": hits / n_hits if n_hits else float("nan"),
                   "L": L if base not in (None, "ppo") else None, "wall_s": round(time.time() - t0, 2)}
            if system is not None:
                em = system.episode_metrics()
                rec.update({k: em[k] for k in ("equipped_vehicles", "equipped_mean_waiting_time_s",
                                               "unequipped_mean_waiting_time_s", "glosa_advised_vehicle_s",
                                               "glosa_wrong_forecast_s")})
                if em["glosa_messages"]:
                    rec["mean_delivered_L"] = em["glosa_delivered_steps"] / em["glosa_messages"]
            out.append(rec)
    finally:
        top.close()
    return out, recorder


# ---------------------------------------------------------------- main
def busiest_approach(recorders: dict, window) -> tuple[str, list[int], int]:
    """The approach with the most recorded vehicle-seconds in ``window``: (edge, its link
    indices, its through-lane link shown as the signal band)."""
    from forl_ma.envs import intersection_v0
    from forl_ma.envs.tsc.network import build_signals, read_net
    from forl_ma.glosa.trajectories import approach_links

    net = intersection_v0.NET_FILE
    lanes = build_signals(read_net(net), net)[TLS].link_lanes
    count: dict[str, int] = {}
    for rec in recorders.values():
        for r in rec.rows:
            if window[0] <= r[0] <= window[1] and lanes[r[2]] is not None:
                edge = lanes[r[2]].rsplit("_", 1)[0]
                count[edge] = count.get(edge, 0) + 1
    edge = max(count, key=count.get) if count else lanes[0].rsplit("_", 1)[0]
    links = approach_links(lanes, edge)
    through = [i for i in links if lanes[i].endswith("_1")]
    return edge, links, (through or links)[0]


def summarise(episodes: list[dict], rows: list[str]) -> list[dict]:
    table = []
    for row in rows:
        eps = [e for e in episodes if e["row"] == row]
        if not eps:
            continue
        line = {"row": row, "label": LABELS[row], "n": len(eps)}
        for key in ("mean_waiting_time_s", "total_co2_kg", "IF_L", "stops_per_vehicle", "mean_travel_time_s"):
            vals = np.array([e[key] for e in eps], dtype=float)
            line[key] = float(np.mean(vals)) if not np.all(np.isnan(vals)) else float("nan")
            line[key + "_std"] = float(np.std(vals)) if not np.all(np.isnan(vals)) else float("nan")
        table.append(line)
    return table


def print_table(table: list[dict]) -> str:
    lines = [f"{'':32s} {'waiting [s]':>16s} {'CO2 [kg]':>16s} {'IF(L) [%]':>10s} {'stops/veh':>15s} {'travel [s]':>11s}"]
    for t in table:
        if_l = "/" if math.isnan(t["IF_L"]) else f"{100 * t['IF_L']:.1f}"
        lines.append(f"{t['label']:32s} {t['mean_waiting_time_s']:8.1f} ± {t['mean_waiting_time_s_std']:5.1f} "
                     f"{t['total_co2_kg']:8.2f} ± {t['total_co2_kg_std']:5.2f} {if_l:>10s} "
                     f"{t['stops_per_vehicle']:6.3f} ± {t['stops_per_vehicle_std']:.3f} {t['mean_travel_time_s']:8.1f}")
    text = "\n".join(lines)
    print(text, flush=True)
    return text


def checks(table: list[dict]) -> dict:
    """The issue's "Done when" comparisons that the rows present allow."""
    by = {t["row"]: t for t in table}
    out: dict = {}
    if {"fixed", "fixed_glosa"} <= set(by):
        f, g = by["fixed"], by["fixed_glosa"]
        out["fixed_glosa_fewer_stops"] = g["stops_per_vehicle"] < f["stops_per_vehicle"]
        out["fixed_glosa_less_co2"] = g["total_co2_kg"] < f["total_co2_kg"]
    if {"fixed_glosa", "fixed_sumo_glosa"} <= set(by):
        g, s = by["fixed_glosa"]["mean_waiting_time_s"], by["fixed_sumo_glosa"]["mean_waiting_time_s"]
        out["fixed_glosa_vs_sumo_waiting_rel"] = (g - s) / s if s else float("nan")
        out["fixed_glosa_within_10pct_of_sumo_or_better"] = g <= 1.1 * s
    if {"forl5_glosa_ft", "ppo"} <= set(by):
        out["forl5_glosa_ft_beats_ppo_waiting"] = by["forl5_glosa_ft"]["mean_waiting_time_s"] < by["ppo"]["mean_waiting_time_s"]
    if {"ppo", "ppo_glosa"} <= set(by):
        out["ppo_glosa_minus_ppo_waiting_s"] = by["ppo_glosa"]["mean_waiting_time_s"] - by["ppo"]["mean_waiting_time_s"]
    for other in ("forl2_glosa_ft", "forl10_glosa_ft", "forl10_glosa_ft_conf"):
        if {other, "forl5_glosa_ft"} <= set(by):
            out[f"{other}_minus_forl5_ft_waiting_s"] = by[other]["mean_waiting_time_s"] - by["forl5_glosa_ft"]["mean_waiting_time_s"]
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--rows", default=",".join(ROWS), help="comma-separated subset of: " + ", ".join(ROWS))
    p.add_argument("--timesteps", type=int, default=30000, help="training steps per base model")
    p.add_argument("--ft-timesteps", type=int, default=15000, help="fine-tuning steps under GLOSA")
    p.add_argument("--seeds", default="0,1", help="training seeds, comma-separated")
    p.add_argument("--eval-episodes", type=int, default=4)
    p.add_argument("--eval-seed", type=int, default=1000, help="env seed of the first evaluation episode")
    p.add_argument("--episode-seconds", type=int, default=1200)
    p.add_argument("--n-envs", type=int, default=2)
    p.add_argument("--n-steps", type=int, default=512, help="PPO rollout steps per env copy")
    p.add_argument("--kappa", type=float, default=0.1)
    p.add_argument("--lam", type=float, default=0.5)
    p.add_argument("--beta", type=float, default=1.0)
    p.add_argument("--glosa", default="{}", help="JSON overrides of the GLOSA config")
    p.add_argument("--tau", type=float, default=0.6, help="confidence threshold of the *_conf row")
    p.add_argument("--plot-window", default="300,600", help="time window [s] of the time-space plots")
    p.add_argument("--out", default="results/glosa")
    p.add_argument("--smoke", action="store_true", help="tiny budgets: proves the pipeline, numbers meaningless")
    a = p.parse_args(argv)
    if a.smoke:
        a.timesteps, a.ft_timesteps, a.eval_episodes, a.episode_seconds, a.n_steps = 256, 128, 1, 180, 64
        a.seeds = "0"
        a.plot_window = "0,180"
        if a.out == "results/glosa":
            a.out = "results/glosa_smoke"
    rows = [r.strip() for r in a.rows.split(",") if r.strip()]
    bad = [r for r in rows if r not in ROWS]
    if bad:
        p.error(f"unknown rows {bad}; known: {', '.join(ROWS)}")
    seeds = [int(s) for s in a.seeds.split(",")]
    glosa = {**GLOSA_DEFAULTS, **json.loads(a.glosa)}
    from forl_ma.glosa import GlosaConfig, plot_time_space

    GlosaConfig.coerce(glosa)  # validate early
    window = tuple(float(x) for x in a.plot_window.split(","))
    import torch as th

    th.set_num_threads(1)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    t_start = time.time()
    log_lines: list[str] = []

    def log(msg: str) -> None:
        line = f"[{time.time() - t_start:7.1f} s] {msg}"
        log_lines.append(line)
        print(line, flush=True)

    episodes: list[dict] = []
    recorders: dict[str, dict] = {"forl5": {}, "fixed": {}}
    for seed in seeds:
        for row in rows:
            base, glosa_on, ft = SPEC[row]
            if (base is None or base.startswith("plan")) and seed != seeds[0]:
                continue  # nothing trained: the same episodes for every seed
            model = None
            if base is not None and not base.startswith("plan"):
                _, model = get_finetuned(base, seed, a, glosa, log) if ft else get_base(base, seed, a, log)
            plot = seed == seeds[0] and row in ("forl5", "forl5_glosa", "forl5_glosa_ft", "fixed", "fixed_glosa",
                                                "fixed_sumo_glosa")
            t0 = time.time()
            eps, rec = evaluate_row(row, model, a, glosa, seed, recorder_window=window if plot else None)
            episodes.extend(eps)
            if rec is not None:
                recorders["forl5" if row.startswith("forl5") else "fixed"][LABELS[row]] = rec
            log(f"evaluated {row} seed {seed}: {len(eps)} episodes in {time.time() - t0:.0f} s, "
                f"waiting {np.mean([e['mean_waiting_time_s'] for e in eps]):.1f} s")
    table = summarise(episodes, rows)
    print()
    text = print_table(table)
    result_checks = checks(table)
    print("\nchecks:", json.dumps(result_checks, indent=1))
    plots = []
    for key, recs in recorders.items():
        if recs:
            approach, links, signal_link = busiest_approach(recs, window)
            path = str(out / f"time_space_{key}.png")
            plot_time_space(recs, path, links, t_window=window, signal_link=signal_link,
                            title=f"intersection_v0, approach {approach} (signal: link {signal_link}, through)")
            plots.append(path)
    write_csv_atomic(out / "episodes.csv", episodes)
    write_csv_atomic(out / "table.csv", table)
    write_json_atomic(out / "results.json", {
        "table": table, "checks": result_checks, "table_text": text, "episodes": episodes,
        "budgets": {"timesteps": a.timesteps, "ft_timesteps": a.ft_timesteps, "seeds": seeds,
                    "eval_episodes": a.eval_episodes, "eval_seed": a.eval_seed, "episode_seconds": a.episode_seconds,
                    "n_envs": a.n_envs, "n_steps": a.n_steps, "kappa": a.kappa, "lam": a.lam, "beta": a.beta},
        "glosa": glosa, "plots": plots, "wall_s": round(time.time() - t_start, 1), "log": log_lines,
        "argv": sys.argv, "cpu_count": os.cpu_count(), "load_avg_at_end": os.getloadavg(),
        "smoke": a.smoke,
    })
    log(f"wrote {out}/table.csv, episodes.csv, results.json, {', '.join(Path(x).name for x in plots)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
