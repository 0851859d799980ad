"""The rows of the paper's Table 4 on ``intersection_v0``: one signal controller (a trained PPO
or FoRL model, SUMO's fixed-time program, or that program announced L decisions ahead) with or
without GLOSA vehicles, evaluated over seeded episodes.

Shared by ``benchmarks/glosa.py`` (the whole table) and ``forl-ma demo`` (its main rows).

Row names: ``ppo``, ``ppo_glosa``, ``ppo_glosa_ft``, ``forl{L}``, ``forl{L}_glosa``,
``forl{L}_glosa_ft`` (L = 2, 5, 10), ``forl10_glosa_ft_conf`` (forecast steps delivered only
up to the first with policy probability < τ), ``fixed``, ``fixed_glosa``, ``fixed_sumo_glosa``
(SUMO's ``device.glosa`` reading the static plan), ``plan{L}_glosa`` (L = 1, 2, 5, 10).

Per-episode metrics (:func:`evaluate_row`): mean waiting time per vehicle [s], total CO2 [kg],
stops per vehicle, mean travel time / time loss [s], vehicles inserted, throughput, the
insertion backlog (vehicles due but never inserted by the episode's end), IF(L) (share of
decisions whose L announced actions were all executed), and with GLOSA the equipped /
unequipped split.
"""

from __future__ import annotations

import math
import time

import numpy as np

from forl_ma.envs import intersection_v0
from forl_ma.envs.spec import EnvSpec, build_env
from forl_ma.envs.tsc.network import build_signals, read_net
from forl_ma.forl import ForecastStats
from forl_ma.forl.spec import ForecastSpec
from forl_ma.glosa.trajectories import TrajectoryRecorder, approach_links, plot_time_space
from forl_ma.probes.policies import PolicyOutput, ProbePolicy
from forl_ma.runs.rollout import as_policies, rollout

#: the light of ``intersection_v0``
TLS = "A0"
#: GLOSA settings of the table: penetration 1, range 250 m, v_min 5 m/s, a_max 2 m/s², T_act 60 s,
#: the paper's Algorithm 1 (pinned: the shipped demo table is made with it)
GLOSA_DEFAULTS = dict(penetration=1.0, range_m=250.0, v_min=5.0, a_max=2.0, horizon_s=60.0, advisory="paper")

#: SB3 settings of the table's trained agents (``benchmarks/glosa.py``, the shipped demo checkpoints)
TRAIN_ALGO_KWARGS = dict(n_steps=512, batch_size=128, n_epochs=5, gamma=0.99, learning_rate=3e-4)
#: FoRL weights of the table's FoRL lights: RC+LC, κ = 0.1, λ = 0.5, β = 1 (the defaults of
#: ForecastSpec and LossConditioningSpec, which the table's training uses)

LABELS = {
    "ppo": "PPO",
    "ppo_glosa": "PPO + GLOSA",
    "ppo_glosa_ft": "PPO + GLOSA + FT",
    "forl2": "FoRL IF L=2",
    "forl5": "FoRL IF L=5",
    "forl10": "FoRL IF L=10",
    "forl2_glosa": "FoRL L=2 + GLOSA",
    "forl5_glosa": "FoRL L=5 + GLOSA",
    "forl10_glosa": "FoRL L=10 + GLOSA",
    "forl2_glosa_ft": "FoRL L=2 + GLOSA + FT",
    "forl5_glosa_ft": "FoRL L=5 + GLOSA + FT",
    "forl10_glosa_ft": "FoRL L=10 + GLOSA + FT",
    "forl10_glosa_ft_conf": "FoRL L=10 + GLOSA + FT, conf. filter",
    "fixed": "fixed-time",
    "fixed_glosa": "fixed-time + GLOSA (ours)",
    "fixed_sumo_glosa": "fixed-time + SUMO device.glosa",
    "plan1_glosa": "fixed-time, L=1 announced + GLOSA",
    "plan2_glosa": "fixed-time, L=2 announced + GLOSA",
    "plan5_glosa": "fixed-time, L=5 announced + GLOSA",
    "plan10_glosa": "fixed-time, L=10 announced + GLOSA",
}
#: base controller of each kind → horizon L of its announcements (PPO: its current action)
HORIZON = {"ppo": 1, "forl2": 2, "forl5": 5, "forl10": 10, "plan1": 1, "plan2": 2, "plan5": 5, "plan10": 10}


def row_spec(row: str) -> tuple[str | None, bool, bool]:
    """``(base, glosa_on, fine_tuned)`` of a row; base is None for SUMO's fixed-time program."""
    if row not in LABELS:
        raise ValueError(f"unknown row {row!r}; known: {', '.join(LABELS)}")
    base = row.split("_", 1)[0]
    return (None if base == "fixed" else base), "glosa" in row and row != "fixed_sumo_glosa", "_ft" in row


def row_env_spec(row: str, glosa: dict, *, episode_seconds: float, kappa: float = 0.0, beta: float = 1.0) -> EnvSpec:
    """The :class:`~forl_ma.envs.spec.EnvSpec` of one row: ``intersection_v0`` (SUMO running
    the light for the fixed-time rows), GLOSA when the row has it, and the FoRL wrapper
    (L = the row's horizon) for the FoRL rows. ``kappa``/``beta`` only shape the wrapper's
    r_pred (reported, not used to act)."""
    base, glosa_on, _ = row_spec(row)
    kw: dict = dict(episode_seconds=episode_seconds, reward_scale=0.01, emissions_device=True)
    if base is None:
        kw["sumo_programs"] = {TLS: "static"}
    if row == "fixed_sumo_glosa":
        kw["sumo_args"] = [
            "--device.glosa.probability",
            "1",
            "--device.glosa.range",
            str(_range_m(glosa)),
            "--device.glosa.min-speed",
            str(glosa["v_min"]),
        ]
    forecast = ForecastSpec(horizon=HORIZON[base], kappa=kappa, beta=beta) if base not in (None, "ppo") else None
    return EnvSpec("intersection_v0", kwargs=kw, glosa=glosa if glosa_on else None, forecast=forecast)


def _range_m(glosa: dict) -> float:
    """The GLOSA range [m] for SUMO's device and the trajectory recorder: the config's, or
    the table's 250 m where the config has no fixed range (``range_m=None``)."""
    r = glosa.get("range_m")
    return float(r) if r is not None else float(GLOSA_DEFAULTS["range_m"])


class PlanPolicy(ProbePolicy):
    """Announces the fixed-time plan's next L decisions (the ``plan{L}`` rows): element k is
    the green phase the network's fixed-time program shows at ``sim_time + k·Δt``."""

    markov = False
    non_markov_reason = "follows the fixed-time program's clock"

    def __init__(self, raw_env, horizon: int):
        self.signal, self.delta_t, self.horizon = raw_env.signals[TLS], float(raw_env.delta_t), int(horizon)

    def act(self, obs, infos=None) -> PolicyOutput:
        acts = [
            [self.signal.fixed_time_green(info["sim_time"] + self.delta_t * k) for k in range(self.horizon)]
            for info in infos
        ]
        return PolicyOutput(actions=np.asarray(acts, dtype=np.int64))


class SumoRunsLight(ProbePolicy):
    """The fixed-time rows: SUMO runs the light; the action sent is ignored."""

    markov = False
    non_markov_reason = "SUMO runs the light"

    def act(self, obs, infos=None) -> PolicyOutput:
        return PolicyOutput(actions=np.asarray([info["green_phase"] for info in infos], dtype=np.int64))


def evaluate_row(
    row: str,
    model,
    glosa: dict,
    *,
    episodes: int,
    eval_seed: int,
    episode_seconds: float,
    kappa: float = 0.0,
    beta: float = 1.0,
    tau: float = 0.6,
    train_seed: int | None = None,
    record: bool = False,
):
    """``(per-episode metrics, TrajectoryRecorder or None)`` of one row; episode i resets with
    ``eval_seed + i``.

    Args:
        model: an SB3 model (PPO / FoRL rows) or None (fixed-time and plan rows).
        glosa: GLOSA config dict (see :class:`~forl_ma.glosa.GlosaConfig`).
        record: record the first episode's trajectories near the light (for the time-space plot).
    """
    base, glosa_on, _ = row_spec(row)
    if row.endswith("_conf"):
        glosa = {**glosa, "confidence_tau": tau}
    if (model is None) != (base is None or base.startswith("plan")):
        raise ValueError(f"row {row!r} needs {'no model' if model is None else 'a trained model'}")
    top = build_env(row_env_spec(row, glosa, episode_seconds=episode_seconds, kappa=kappa, beta=beta))
    raw = top.unwrapped
    system = raw.glosa
    L = HORIZON.get(base, 1) if base else 1
    if model is not None:
        policy = as_policies(model, [TLS])
    else:
        policy = {TLS: PlanPolicy(raw, L) if base is not None else SumoRunsLight()}
    recorder = None
    if record:
        recorder = raw.add_step_listener(TrajectoryRecorder(TLS, range_m=_range_m(glosa), glosa=system))
    out = []
    try:
        forecast_stats, t0 = ForecastStats(), time.time()
        for step in rollout(top, policy, episodes=episodes, seed=eval_seed):
            forecast_stats.add({h: v for h, v in step.infos[TLS].get("forecast_hits", {}).items() if h == L})
            if not step.episode_over:
                continue
            ep = step.episode
            m = dict(raw.episode_metrics)
            rec = {
                "row": row,
                "train_seed": train_seed,
                "episode": ep,
                "env_seed": eval_seed + ep,
                "mean_waiting_time_s": m["mean_waiting_time_s"],
                "total_co2_kg": m["total_co2_kg"],
                "stops_per_vehicle": m["stops_per_vehicle"],
                "mean_travel_time_s": m["mean_travel_time_s"],
                "mean_time_loss_s": m["mean_time_loss_s"],
                "vehicles": m["vehicles"],
                "throughput": m["throughput"],
                "insertion_backlog": m["insertion_backlog"],  # due during the episode, never inserted
                "IF_L": forecast_stats.rates().get(L, float("nan")),
                "L": L if base not in (None, "ppo") else None,
                "wall_s": round(time.time() - t0, 2),
            }
            if system is not None:
                em = system.episode_metrics()
                rec.update(
                    {
                        k: em[k]
                        for k in (
                            "equipped_vehicles",
                            "equipped_mean_waiting_time_s",
                            "unequipped_mean_waiting_time_s",
                            "glosa_advised_vehicle_s",
                            "glosa_wrong_forecast_s",
                        )
                    }
                )
                if em["glosa_messages"]:
                    rec["mean_delivered_L"] = em["glosa_delivered_steps"] / em["glosa_messages"]
            out.append(rec)
            forecast_stats, t0 = ForecastStats(), time.time()
            if recorder is not None and ep == 0 and episodes > 1:
                raw.remove_step_listener(recorder)  # record the first episode only
    finally:
        top.close()
    return out, recorder


SUMMARY_KEYS = ("mean_waiting_time_s", "total_co2_kg", "IF_L", "stops_per_vehicle", "mean_travel_time_s")


def summarise(episodes: list[dict], rows: list[str]) -> list[dict]:
    """One line per row present: mean and std over its episodes (and training seeds)."""
    table = []
    for row in rows:
        eps = [e for e in episodes if e["row"] == row]
        if not eps:
            continue
        line = {"row": row, "label": LABELS[row], "n": len(eps)}
        for key in SUMMARY_KEYS:
            vals = np.array([e[key] for e in eps], dtype=float)
            defined = not np.all(np.isnan(vals))
            line[key] = float(np.nanmean(vals)) if defined else float("nan")
            line[key + "_std"] = float(np.nanstd(vals)) if defined else float("nan")
        table.append(line)
    return table


def format_table(table: list[dict]) -> str:
    """The summary as aligned text: waiting [s], CO2 [kg], IF(L) [%], stops/veh, travel [s]."""
    lines = [
        f"{'':38s} {'waiting [s]':>16s} {'CO2 [kg]':>16s} {'IF(L) [%]':>10s} {'stops/veh':>15s} {'travel [s]':>11s}"
    ]
    for t in table:
        if_l = "/" if math.isnan(t["IF_L"]) else f"{100 * t['IF_L']:.1f}"
        lines.append(
            f"{t['label']:38s} {t['mean_waiting_time_s']:8.1f} ± {t['mean_waiting_time_s_std']:5.1f} "
            f"{t['total_co2_kg']:8.2f} ± {t['total_co2_kg_std']:5.2f} {if_l:>10s} "
            f"{t['stops_per_vehicle']:6.3f} ± {t['stops_per_vehicle_std']:.3f} {t['mean_travel_time_s']:8.1f}"
        )
    return "\n".join(lines)


def busiest_approach(recorders: dict, window: tuple[float, float]) -> tuple[str, list[int], int]:
    """The approach with the most recorded vehicle-seconds in ``window`` [s]: (edge, its link
    indices, its through-lane link shown as the signal band)."""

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


def plot_rows(recorders: dict, path: str, window: tuple[float, float]) -> str:
    """Figure-5-style time-space plot of the recorded rows (label → TrajectoryRecorder) on the
    busiest approach; returns ``path``."""

    approach, links, signal_link = busiest_approach(recorders, window)
    plot_time_space(
        recorders,
        path,
        links,
        t_window=window,
        signal_link=signal_link,
        title=f"intersection_v0, approach {approach} (signal: link {signal_link}, through)",
    )
    return path
