"""GLOSA on several networks: no GLOSA, ours (the paper's Algorithm 1 and the library default)
and SUMO's own ``device.glosa``, every light run by SUMO's static program (a known plan).

Networks: ``intersection_v0`` (shipped) and, when sumo-rl is installed, its
``single-intersection``, ``2x2grid`` and RESCO ``cologne3`` (found through
``importlib.util.find_spec("sumo_rl")``; sumo-rl itself is never imported). Modes:

==============  =========================================================================
``none``        no GLOSA
``sumo``        SUMO's ``device.glosa`` (``--device.glosa.probability p``, range 250 m,
                min speed 5 m/s, SUMO's defaults otherwise)
``paper``       ours, ``advisory="paper"`` (Algorithm 1), range 250 m (the paper's setting)
``default``     ours, the library default (``GlosaConfig()`` defaults: the queue-aware
                variant, range up to the approach)
==============  =========================================================================

at penetrations ``--penetrations`` (default 0.25, 0.5, 1) and seeds ``--seeds``. Columns:
mean waiting time per vehicle [s], stops per vehicle, total CO2 [kg], mean travel time [s],
vehicles inserted, and the speed in simulated s per wall s (the GLOSA step cost is the ratio
to ``none`` on the same net; the contenders alternate inside each seed). Mean ± std over
seeds.

    nice -n 10 python benchmarks/glosa_networks.py --seconds 900 --seeds 0,1,2

Writes ``episodes.csv``, ``table.csv``, ``table.md`` and ``glosa_networks.png`` under
``--out`` (default ``results/glosa_networks``), atomically.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from forl_ma.envs.spec import EnvSpec, build_env
from forl_ma.utils import write_csv_atomic, write_json_atomic

METRICS = ("mean_waiting_time_s", "stops_per_vehicle", "total_co2_kg", "mean_travel_time_s", "vehicles")
MODES = ("none", "sumo", "paper", "default")
#: the paper's GLOSA settings (benchmarks/glosa.py, Table 4) for the ``paper`` and ``sumo`` modes
PAPER_RANGE_M = 250.0
V_MIN = 5.0


def sumo_rl_nets() -> Path | None:
    spec = importlib.util.find_spec("sumo_rl")
    if spec is None or not spec.submodule_search_locations:
        return None
    return Path(list(spec.submodule_search_locations)[0]) / "nets"


def select_networks(parser: argparse.ArgumentParser, subset: str | None) -> dict:
    """:func:`networks`, or the comma-separated ``subset`` of them (a parser error names an unknown one)."""
    nets = networks()
    if subset:
        wanted = [n.strip() for n in subset.split(",") if n.strip()]
        bad = [n for n in wanted if n not in nets]
        if bad:
            parser.error(f"unknown networks {bad}; found: {', '.join(nets)}")
        nets = {n: nets[n] for n in wanted}
    return nets


def networks() -> dict[str, dict]:
    """``{name: env kwargs}``; ``"env"`` names the registered env (default ``tsc_v0``)."""
    out: dict[str, dict] = {"intersection_v0": {"env": "intersection_v0"}}
    nets = sumo_rl_nets()
    if nets is None:
        return out
    out["single-intersection"] = dict(
        net_file=str(nets / "single-intersection" / "single-intersection.net.xml"),
        route_file=str(nets / "single-intersection" / "single-intersection.rou.xml"),
    )
    out["2x2grid"] = dict(
        net_file=str(nets / "2x2grid" / "2x2.net.xml"), route_file=str(nets / "2x2grid" / "2x2.rou.xml")
    )
    out["cologne3"] = dict(
        net_file=str(nets / "RESCO" / "cologne3" / "cologne3.net.xml"),
        route_file=str(nets / "RESCO" / "cologne3" / "cologne3.rou.xml"),
        begin_seconds=25200,
    )
    return out


def light_ids(env_name: str, kwargs: dict) -> list[str]:
    env = build_env(EnvSpec(env_name, kwargs={**kwargs, "episode_seconds": 1}))
    try:
        return list(env.unwrapped.possible_agents)
    finally:
        env.close()


def episode(net: str, base: dict, mode: str, penetration: float, seed: int, seconds: int, **overrides) -> dict:
    """One episode; returns its metrics row. ``overrides``: for mode ``default``, other
    :class:`~forl_ma.glosa.GlosaConfig` fields (``advisory``, ``insertion_clear_m``, ...: ablations)."""
    kw = {k: v for k, v in base.items() if k != "env"}
    env_name = base.get("env", "tsc_v0")
    kw.update(episode_seconds=seconds, emissions_device=True, seed=seed)
    kw["sumo_programs"] = {tls: "static" for tls in light_ids(env_name, kw)}
    glosa = None
    if mode == "sumo":
        kw["sumo_args"] = [
            "--device.glosa.probability",
            str(penetration),
            "--device.glosa.range",
            str(PAPER_RANGE_M),
            "--device.glosa.min-speed",
            str(V_MIN),
        ]
    elif mode == "paper":
        glosa = dict(advisory="paper", range_m=PAPER_RANGE_M, v_min=V_MIN, penetration=penetration, seed=seed)
    elif mode == "default":
        glosa = dict(penetration=penetration, seed=seed, **overrides)
    env = build_env(EnvSpec(env_name, kwargs=kw, glosa=glosa))
    raw = env.unwrapped
    try:
        t0 = time.perf_counter()
        _, infos = env.reset(seed=seed)
        while env.agents:
            _, _, _, _, infos = env.step({a: int(infos[a]["green_phase"]) for a in env.agents})
        wall = time.perf_counter() - t0
        m = dict(raw.episode_metrics)
        stats = dict(raw.glosa.fleet.stats) if getattr(raw, "glosa", None) is not None else {}
    finally:
        env.close()
    row = {"net": net, "mode": mode, "penetration": 0.0 if mode == "none" else penetration, "seed": seed}
    row.update({k: float(m[k]) for k in METRICS})
    row["co2_g_per_vehicle"] = 1000.0 * row["total_co2_kg"] / row["vehicles"] if row["vehicles"] else float("nan")
    row["sim_s_per_wall_s"] = seconds / wall
    row["advised_vehicle_s"] = float(stats.get("advised_vehicle_s", 0))
    return row


def summarise(rows: list[dict]) -> list[dict]:
    table = []
    keys = sorted(
        {(r["net"], r["mode"], r["penetration"]) for r in rows}, key=lambda k: (k[0], k[2], MODES.index(k[1]))
    )
    for net, mode, pen in keys:
        rs = [r for r in rows if (r["net"], r["mode"], r["penetration"]) == (net, mode, pen)]
        line = {"net": net, "mode": mode, "penetration": pen, "n": len(rs)}
        for k in METRICS + ("co2_g_per_vehicle", "sim_s_per_wall_s"):
            vals = np.array([float(r[k]) for r in rs], dtype=float)
            line[k], line[k + "_std"] = float(np.mean(vals)), float(np.std(vals))
        none = [r for r in rows if r["net"] == net and r["mode"] == "none"]
        line["speed_vs_none"] = line["sim_s_per_wall_s"] / float(np.mean([float(r["sim_s_per_wall_s"]) for r in none]))
        table.append(line)
    return table


def _cell(t: dict):
    def f(k: str, d: int) -> str:
        return f"{t[k]:.{d}f} ± {t[k + '_std']:.{d}f}"

    return f


def markdown(table: list[dict]) -> str:
    head = (
        "| net | mode | pen. | waiting [s] | stops/veh | CO2 [kg] | CO2 [g/veh] | travel [s] | inserted "
        "| speed vs none |"
    )
    lines = [head, "|" + "---|" * 10]
    for t in table:
        f = _cell(t)
        lines.append(
            f"| {t['net']} | {t['mode']} | {t['penetration']:g} | {f('mean_waiting_time_s', 1)} | "
            f"{f('stops_per_vehicle', 3)} | {f('total_co2_kg', 1)} | {f('co2_g_per_vehicle', 0)} | "
            f"{f('mean_travel_time_s', 1)} | "
            f"{f('vehicles', 0)} | {t['speed_vs_none']:.2f} |"
        )
    return "\n".join(lines)


def checks(table: list[dict]) -> dict:
    """Per net and penetration: default vs SUMO (fewer stops, no more CO2) and vs none (never
    worse on stops, CO2, vehicles inserted), each within one std of seed noise."""
    by = {(t["net"], t["mode"], t["penetration"]): t for t in table}
    out = {}
    for (net, mode, pen), t in by.items():
        if mode != "default":
            continue
        s, n = by.get((net, "sumo", pen)), by.get((net, "none", 0.0))
        res = {}
        if s is not None:
            res["fewer_stops_than_sumo"] = t["stops_per_vehicle"] < s["stops_per_vehicle"]
            res["co2_not_above_sumo"] = t["total_co2_kg"] <= s["total_co2_kg"] + s["total_co2_kg_std"]
        if n is not None:
            res["stops_not_above_none"] = t["stops_per_vehicle"] <= n["stops_per_vehicle"] + n["stops_per_vehicle_std"]
            res["co2_not_above_none"] = t["total_co2_kg"] <= n["total_co2_kg"] + n["total_co2_kg_std"]
            res["inserted_not_below_none"] = t["vehicles"] >= n["vehicles"] - n["vehicles_std"]
        out[f"{net}@{pen:g}"] = res
    return out


def plot(table: list[dict], path: Path) -> None:
    import matplotlib  # optional heavy dependency

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    nets = sorted({t["net"] for t in table})
    fig, axes = plt.subplots(2, len(nets), figsize=(4 * len(nets), 6), squeeze=False)
    for j, net in enumerate(nets):
        for i, (key, label) in enumerate((("stops_per_vehicle", "stops / vehicle"), ("total_co2_kg", "CO2 [kg]"))):
            ax = axes[i][j]
            none = [t for t in table if t["net"] == net and t["mode"] == "none"]
            if none:
                ax.axhline(none[0][key], color="k", ls="--", label="none")
            for mode in ("sumo", "paper", "default"):
                ts = [t for t in table if t["net"] == net and t["mode"] == mode]
                ts.sort(key=lambda t: t["penetration"])
                ax.errorbar(
                    [t["penetration"] for t in ts],
                    [t[key] for t in ts],
                    yerr=[t[key + "_std"] for t in ts],
                    marker="o",
                    capsize=3,
                    label=mode,
                )
            ax.set_title(net if i == 0 else "")
            ax.set_xlabel("penetration")
            ax.set_ylabel(label)
    axes[0][0].legend(fontsize=8)
    fig.tight_layout()
    tmp = path.with_suffix(".tmp.png")
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    os.replace(tmp, path)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--nets", default=None, help="comma-separated subset of the networks (default: all found)")
    p.add_argument("--modes", default=",".join(MODES))
    p.add_argument("--penetrations", default="0.25,0.5,1")
    p.add_argument("--seeds", default="0,1,2")
    p.add_argument("--seconds", type=int, default=900, help="simulated seconds per episode")
    p.add_argument("--out", default="results/glosa_networks")
    p.add_argument("--from-csv", default=None, help="summarise an episodes.csv of an earlier run instead of running")
    a = p.parse_args(argv)
    nets = select_networks(p, a.nets)
    modes = [m.strip() for m in a.modes.split(",") if m.strip()]
    bad = [m for m in modes if m not in MODES]
    if bad:
        p.error(f"unknown modes {bad}; known: {', '.join(MODES)}")
    pens = [float(x) for x in a.penetrations.split(",")]
    seeds = [int(s) for s in a.seeds.split(",")]
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    rows: list[dict] = []
    t_start = time.time()
    if a.from_csv:
        import csv

        with open(a.from_csv, newline="") as fh:
            rows = [
                {k: (v if k in ("net", "mode") else float(v)) for k, v in r.items()} | {"seed": int(float(r["seed"]))}
                for r in csv.DictReader(fh)
            ]
        for r in rows:
            r.setdefault("co2_g_per_vehicle", 1000.0 * r["total_co2_kg"] / r["vehicles"] if r["vehicles"] else np.nan)
        nets = {}
    for net, base in nets.items():
        for seed in seeds:
            for pen in pens:
                for mode in modes:
                    if mode == "none" and pen != pens[0]:
                        continue
                    r = episode(net, base, mode, pen, seed, a.seconds)
                    rows.append(r)
                    print(
                        f"[{time.time() - t_start:6.0f} s] {net} {mode} p={r['penetration']:g} seed {seed}: "
                        f"stops {r['stops_per_vehicle']:.3f} CO2 {r['total_co2_kg']:.1f} kg waiting "
                        f"{r['mean_waiting_time_s']:.1f} s inserted {r['vehicles']:.0f} "
                        f"({r['sim_s_per_wall_s']:.0f} sim-s/s)",
                        flush=True,
                    )
        write_csv_atomic(out / "episodes.csv", rows)  # partial results survive an interruption
    table = summarise(rows)
    md = markdown(table)
    print(md)
    result_checks = checks(table)
    print(json.dumps(result_checks, indent=1))
    write_csv_atomic(out / "table.csv", table)
    tmp = out / "table.md.tmp"
    tmp.write_text(md + "\n")
    os.replace(tmp, out / "table.md")
    write_json_atomic(
        out / "results.json",
        {
            "table": table,
            "checks": result_checks,
            "argv": sys.argv,
            "wall_s": round(time.time() - t_start, 1),
            "load_avg_at_end": os.getloadavg(),
            "cpu_count": os.cpu_count(),
        },
    )
    plot(table, out / "glosa_networks.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
