"""GLOSA step cost: the speed of an env with GLOSA relative to the same env without it.

On every network of ``benchmarks/glosa_networks.py`` (the same episodes: SUMO's static
programs, penetration 1, seed 0), each round runs ``none`` (no GLOSA), ``default`` (ours, the
library default) and ``paper`` (ours, Algorithm 1, range 250 m) back to back, in a rotated
order per round so that neither contender always runs first. Each episode is timed from
``reset`` to its end in simulated seconds per wall second and per CPU second of this process
(libsumo runs SUMO in-process, so CPU time covers SUMO and Python and is the figure to trust
on a loaded machine; wall time is what a user waits). Reported per net: the median over
rounds of each contender's speed and of the ratio ``with GLOSA / without`` inside the round.
The target is a ratio ≥ 0.5.

    nice -n 10 python benchmarks/glosa_speed.py --rounds 5 --seconds 900

Writes ``speed.csv`` (one row per episode), ``table.md`` and ``results.json`` under ``--out``
(default ``results/glosa_speed``), atomically.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import glosa_networks as gn  # noqa: E402

from forl_ma.envs.spec import EnvSpec, build_env  # noqa: E402
from forl_ma.utils import write_csv_atomic, write_json_atomic  # noqa: E402

CONTENDERS = ("none", "default", "paper")


def timed_episode(net: str, base: dict, mode: str, seconds: int) -> dict:
    """One episode of ``glosa_networks.episode``'s setup; its wall and CPU speed."""
    kw = {k: v for k, v in base.items() if k != "env"}
    env_name = base.get("env", "tsc_v0")
    kw.update(episode_seconds=seconds, emissions_device=True, seed=0)
    kw["sumo_programs"] = {tls: "static" for tls in gn.light_ids(env_name, kw)}
    glosa = None
    if mode == "paper":
        glosa = dict(advisory="paper", range_m=gn.PAPER_RANGE_M, v_min=gn.V_MIN, penetration=1.0, seed=0)
    elif mode == "default":
        glosa = dict(penetration=1.0, seed=0)
    env = build_env(EnvSpec(env_name, kwargs=kw, glosa=glosa))
    try:
        w0, c0 = time.perf_counter(), time.process_time()
        _, infos = env.reset(seed=0)
        while env.agents:
            _, _, _, _, infos = env.step({a: int(infos[a]["green_phase"]) for a in env.agents})
        wall, cpu = time.perf_counter() - w0, time.process_time() - c0
        vehicles = float(env.unwrapped.episode_metrics["vehicles"])
    finally:
        env.close()
    return {"sim_s_per_wall_s": seconds / wall, "sim_s_per_cpu_s": seconds / cpu, "vehicles": vehicles}


def summarise(rows: list[dict]) -> list[dict]:
    """Per net and GLOSA contender: median speeds and median in-round ratios to ``none``."""
    out = []
    for net in dict.fromkeys(r["net"] for r in rows):
        by = {(r["round"], r["mode"]): r for r in rows if r["net"] == net}
        rounds = sorted({k[0] for k in by})
        for mode in CONTENDERS[1:]:
            pairs = [(by[(k, mode)], by[(k, "none")]) for k in rounds if (k, mode) in by and (k, "none") in by]
            if not pairs:
                continue
            line = {"net": net, "mode": mode, "rounds": len(pairs)}
            for unit in ("wall", "cpu"):
                key = f"sim_s_per_{unit}_s"
                line[f"none_{unit}"] = float(np.median([b[key] for _, b in pairs]))
                line[f"glosa_{unit}"] = float(np.median([a[key] for a, _ in pairs]))
                ratios = np.array([a[key] / b[key] for a, b in pairs])
                line[f"ratio_{unit}"] = float(np.median(ratios))
                line[f"ratio_{unit}_min"] = float(ratios.min())
            out.append(line)
    return out


def markdown(table: list[dict]) -> str:
    lines = [
        "| net | GLOSA | rounds | none [sim-s/CPU-s] | GLOSA [sim-s/CPU-s] | ratio CPU (min) "
        "| none [sim-s/wall-s] | GLOSA [sim-s/wall-s] | ratio wall (min) |",
        "|" + "---|" * 9,
    ]
    for t in table:
        lines.append(
            f"| {t['net']} | {t['mode']} | {t['rounds']} | {t['none_cpu']:.0f} | {t['glosa_cpu']:.0f} | "
            f"{t['ratio_cpu']:.2f} ({t['ratio_cpu_min']:.2f}) | {t['none_wall']:.0f} | {t['glosa_wall']:.0f} | "
            f"{t['ratio_wall']:.2f} ({t['ratio_wall_min']:.2f}) |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--nets", default=None, help="comma-separated subset of the networks (default: all found)")
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--seconds", type=int, default=900, help="simulated seconds per episode")
    p.add_argument("--out", default="results/glosa_speed")
    a = p.parse_args(argv)
    nets = gn.select_networks(p, a.nets)
    if a.rounds < 1 or a.seconds < 1:
        p.error("--rounds and --seconds must be >= 1")
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    first = next(iter(nets))
    timed_episode(first, nets[first], "default", 10)  # imports and libsumo's first start out of the timing
    rows: list[dict] = []
    for net, base in nets.items():
        for k in range(a.rounds):
            order = CONTENDERS[k % len(CONTENDERS) :] + CONTENDERS[: k % len(CONTENDERS)]
            for mode in order:
                r = {"net": net, "round": k, "mode": mode, **timed_episode(net, base, mode, a.seconds)}
                r["load_1min"] = os.getloadavg()[0]
                rows.append(r)
                print(
                    f"{net} round {k} {mode}: {r['sim_s_per_cpu_s']:.0f} sim-s/CPU-s "
                    f"{r['sim_s_per_wall_s']:.0f} sim-s/wall-s (load {r['load_1min']:.1f})",
                    flush=True,
                )
        write_csv_atomic(out / "speed.csv", rows)
    table = summarise(rows)
    md = markdown(table)
    print(md)
    tmp = out / "table.md.tmp"
    tmp.write_text(md + "\n")
    os.replace(tmp, out / "table.md")
    write_json_atomic(
        out / "results.json",
        {"table": table, "argv": sys.argv, "load_avg_at_end": os.getloadavg(), "cpu_count": os.cpu_count()},
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
