"""Simulated seconds per wall second of the traffic env against SUMO's own cost and sumo-rl.

On four networks of the installed ``sumo-rl`` package (``single-intersection``, ``2x2grid``,
RESCO ``grid4x4`` and RESCO ``cologne8`` from its ``begin`` second), 900 s episodes, 3 s
decisions, 2 s yellow, 5 s min green, no teleports (sumo-rl's dynamics), masked random actions:

- ``bare_replay``  bare libsumo stepping *exactly* the simulation ``ours`` makes: the light
                   states of an untimed ``ours`` episode (same seed, same random actions)
                   replayed second by second (set only when they change), nothing read — the
                   physical floor of our env on identical traffic;
- ``ours``         ``tsc_v0`` with its default measurements (``co2="all"``: network CO2 every
                   second, ``vehicle_records=True``: trip records → the paper's metrics);
- ``ours_lean``    ``co2="none", vehicle_records=False``;
- ``ours_fast``    lean and ``waiting="meandata"`` (opt-in: SUMO's laneData sums the waiting
                   vehicle-seconds, read once per decision; 0-0.2 % lower than the exact count);
- ``sumo_rl``      ``sumo_rl.SumoEnvironment`` (multi-agent, ``delta_time=3``) on libsumo
                   (``LIBSUMO_AS_TRACI=1``), ``action_space.sample()`` per light.

Every measurement runs in a fresh subprocess (libsumo: one simulation per process), timed
inside it (no interpreter start, no SUMO load); the kinds are interleaved over ``--rounds``
rounds and the ratios are paired within a round, then the median is reported (and the ratio
of the best runs). For ``ours`` the benchmark also times every ``simulationStep`` call: the rest
of the loop is the env's Python time, reported per light per decision.

Worker scaling (``--workers``): the aggregate in-loop throughput of 1 and 2 concurrent
``ParallelVecEnv(subprocess=True)`` copies of ``ours`` on single-intersection (each copy its own
worker process, random actions from the parent, as in training), and of 1 and 2 independent
processes running ``ours`` (what the machine's cores allow).

Usage: ``python benchmarks/tsc_throughput.py [--seconds 900] [--rounds 3] [--nets ...]``.
Needs ``sumo-rl`` installed (``pip install sumo-rl==1.4.5``; used only here). Writes
``results/tsc_throughput.json`` and ``.csv``. Run it with ``nice`` on a shared machine and
state ``uptime`` beside its figures.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import random
import statistics
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from forl_ma.envs.tsc.sumo_command import base_sumo_args  # noqa: E402

KINDS = ("bare_replay", "ours", "ours_lean", "ours_fast", "sumo_rl")
NET_NAMES = ("single-intersection", "2x2grid", "grid4x4", "cologne8")
#: sumo-rl's dynamics, used by every contender
TIMINGS = dict(delta_t=3, yellow_time=2, min_green=5, time_to_teleport=-1)
TARGET_BARE = 0.75  # ours >= 0.75 x bare replay
TARGET_SUMO_RL = 1.5  # ours >= 1.5 x sumo-rl (multi-light nets)
TARGET_FLAT = 1.2  # per-light Python time within 1.2 x single-intersection's
TARGET_WORKERS = 1.7  # 2 workers >= 1.7 x the aggregate of 1


def sumo_rl_nets() -> str:
    spec = importlib.util.find_spec("sumo_rl")
    if spec is None or not spec.submodule_search_locations:
        raise SystemExit("this benchmark needs sumo-rl: pip install sumo-rl==1.4.5")
    return os.path.join(spec.submodule_search_locations[0], "nets")


def net_files(name: str) -> tuple[str, str, int]:
    """(net, routes, begin [s]) of one of :data:`NET_NAMES` in sumo-rl's package."""
    d = sumo_rl_nets()
    if name == "single-intersection":
        f = os.path.join(d, "single-intersection", "single-intersection")
        return f + ".net.xml", f + ".rou.xml", 0
    if name == "2x2grid":
        return os.path.join(d, "2x2grid", "2x2.net.xml"), os.path.join(d, "2x2grid", "2x2.rou.xml"), 0
    import xml.etree.ElementTree as ET

    r = os.path.join(d, "RESCO", name)
    cfg = ET.parse(os.path.join(r, f"{name}.sumocfg")).getroot()
    route = cfg.find("input/route-files").get("value")
    begin = int(float(cfg.find("time/begin").get("value")))
    return os.path.join(r, f"{name}.net.xml"), os.path.join(r, route), begin


# ----------------------------------------------------------------------------- contenders
#: settings of the three variants of ours
VARIANTS = {
    "default": {},
    "lean": dict(co2="none", vehicle_records=False),
    "fast": dict(co2="none", vehicle_records=False, waiting="meandata"),
}


def make_ours(net: str, rou: str, begin: int, seconds: int, lean: bool | str):
    from forl_ma.envs import registry

    extra = VARIANTS[lean if isinstance(lean, str) else ("lean" if lean else "default")]
    return registry.make_parallel_env(
        "tsc_v0", net_file=net, route_file=rou, episode_seconds=seconds, begin_seconds=begin, **TIMINGS, **extra
    )


def random_actions(env, infos, rng: random.Random) -> dict:
    """Uniform over each light's allowed greens (``info["action_mask"]``)."""
    acts = {}
    for a in env.agents:
        m = infos[a].get("action_mask")
        n = env.action_space(a).n
        acts[a] = rng.randrange(n) if m is None else rng.choice([i for i in range(n) if m[i]])
    return acts


def run_ours(net: str, rou: str, begin: int, seconds: int, lean: bool | str = False, record=None) -> dict:
    """One seeded episode; sim-s per wall-s, and the loop's time outside ``simulationStep``."""
    env = make_ours(net, rou, begin, seconds, lean)
    if record is not None:
        env.add_step_listener(record)
    obs, infos = env.reset(seed=0)
    fast = env.sim.fast
    raw_step, in_step = fast.step, [0.0]
    clock = time.process_time  # CPU time: what the env costs, not what other processes take

    def timed_step(t):
        t0 = clock()
        raw_step(t)
        in_step[0] += clock() - t0

    fast.step = timed_step
    rng = random.Random(0)
    decisions, lights = 0, len(env.possible_agents)
    w0, c0 = time.perf_counter(), clock()
    while env.agents:
        obs, _, _, _, infos = env.step(random_actions(env, infos, rng))
        decisions += 1
    cpu, wall = clock() - c0, time.perf_counter() - w0
    env.close()
    return {
        "rate": seconds / wall,
        "cpu_rate": seconds / cpu,
        "python_us_per_light_decision": 1e6 * (cpu - in_step[0]) / (decisions * lights),
        "step_share": in_step[0] / cpu,
    }


def run_bare_replay(net: str, rou: str, begin: int, seconds: int) -> dict:
    """Bare libsumo stepping the simulation ``ours`` makes (every light's recorded states)."""
    import libsumo

    states: list[tuple[str, ...]] = []
    run_ours(net, rou, begin, seconds, record=lambda env: states.append(tuple(s.state for s in env.signals.values())))
    env = make_ours(net, rou, begin, seconds, lean=True)  # only for its light ids
    tls = list(env.signals)
    env.close()
    libsumo.start(["sumo", *base_sumo_args(net, rou, seed=0, time_to_teleport=-1, begin_seconds=begin)])
    set_state, step = libsumo.trafficlight.setRedYellowGreenState, libsumo.simulationStep
    shown: list[str | None] = [None] * len(tls)
    w0, c0 = time.perf_counter(), time.process_time()
    for t, row in enumerate(states):
        for i, st in enumerate(row):
            if st != shown[i]:
                shown[i] = st
                set_state(tls[i], st)
        step(begin + t + 1)
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    libsumo.close()
    return {"rate": len(states) / wall, "cpu_rate": len(states) / cpu}


def run_sumo_rl(net: str, rou: str, begin: int, seconds: int) -> dict:
    """sumo-rl 1.4.5's multi-agent env on libsumo, random actions."""
    os.environ["LIBSUMO_AS_TRACI"] = "1"
    if "SUMO_HOME" not in os.environ:  # sumo-rl insists on it; the eclipse-sumo wheel knows it
        import sumo

        os.environ["SUMO_HOME"] = sumo.SUMO_HOME
    from sumo_rl import SumoEnvironment  # optional, benchmark only

    env = SumoEnvironment(
        net_file=net,
        route_file=rou,
        begin_time=begin,
        num_seconds=seconds,
        delta_time=TIMINGS["delta_t"],
        yellow_time=TIMINGS["yellow_time"],
        min_green=TIMINGS["min_green"],
        time_to_teleport=TIMINGS["time_to_teleport"],
        sumo_seed=0,
        sumo_warnings=False,
    )
    env.reset(seed=0)
    for ts in env.ts_ids:
        env.action_spaces(ts).seed(0)
    w0, c0 = time.perf_counter(), time.process_time()
    done = False
    while not done:
        _, _, dones, _ = env.step({ts: env.action_spaces(ts).sample() for ts in env.ts_ids})
        done = dones["__all__"]
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    simulated = env.sim_step - begin
    env.close()
    return {"rate": simulated / wall, "cpu_rate": simulated / cpu}


def run_vec_env(net: str, rou: str, seconds: int, copies: int) -> dict:
    """``copies`` env copies in worker processes stepped by a ParallelVecEnv; aggregate sim-s/wall-s."""
    import functools

    import numpy as np

    from forl_ma.agents.vec_env import ParallelVecEnv

    fn = functools.partial(make_ours, net, rou, 0, seconds, False)
    vec = ParallelVecEnv([fn] * copies, subprocess=True)
    try:
        vec.seed(0)
        vec.reset()
        infos = list(vec.reset_infos)
        rng = random.Random(0)
        steps = seconds // TIMINGS["delta_t"] - 1  # stay inside one episode (no auto-reset timed)
        pids = [p.pid for p in vec.processes]
        w_cpu0, c0, t0 = _cpu_seconds(pids), time.process_time(), time.perf_counter()
        for _ in range(steps):  # uniform over each slot's allowed greens, as in run_ours
            acts = np.array([rng.choice(np.flatnonzero(info["action_mask"]).tolist()) for info in infos])
            vec.step_async(acts)
            infos = vec.step_wait()[3]
        wall, parent = time.perf_counter() - t0, time.process_time() - c0
        workers = [b - a for a, b in zip(w_cpu0, _cpu_seconds(pids))]
    finally:
        vec.close()
    return {
        "rate": copies * steps * TIMINGS["delta_t"] / wall,
        "wall_us_per_step": 1e6 * wall / steps,
        "parent_cpu_us_per_step": 1e6 * parent / steps,
        "worker_cpu_us_per_step": [1e6 * w / steps for w in workers],
    }


def _cpu_seconds(pids: list[int]) -> list[float]:
    """User + system CPU seconds of each process (Linux ``/proc``; NaN elsewhere)."""
    out = []
    for pid in pids:
        try:
            with open(f"/proc/{pid}/stat") as fh:
                fields = fh.read().rsplit(")", 1)[1].split()
            out.append((int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK"))
        except (OSError, ValueError, IndexError):
            out.append(float("nan"))
    return out


#: the parts of one simulated second of ``ours`` that ``--profile`` times (CPU time)
PROFILE_PARTS = ("sumo_step", "lane_reads", "trip_records", "ticks_etc", "decision_reads", "decision_python")


def run_profile(net: str, rou: str, begin: int, seconds: int, variant: str) -> dict:
    """CPU µs per simulated second of each part of an ``ours`` episode (:data:`PROFILE_PARTS`).

    ``sumo_step``: libsumo's ``simulationStep``; ``lane_reads``: the per-second lane getters
    (halting vehicles, CO2, network CO2); ``trip_records``: the arrived vehicles' records;
    ``ticks_etc``: the lights' per-second states and the loop; ``decision_reads``: the lanes'
    vehicles, positions and accelerations at decisions; ``decision_python``: everything else of a
    step (actions checked and applied, observations, rewards, infos, the random actions).
    """
    env = make_ours(net, rou, begin, seconds, variant)
    clock = time.process_time
    spent = dict.fromkeys(PROFILE_PARTS, 0.0)

    def timed(fn, part):
        def wrapper(*args):
            t0 = clock()
            try:
                return fn(*args)
            finally:
                spent[part] += clock() - t0

        return wrapper

    obs, infos = env.reset(seed=0)
    fast = env.sim.fast
    fast.step = timed(fast.step, "sumo_step")
    env._sampler.sample = timed(env._sampler.sample, "lane_reads")
    env._sampler.measure = timed(env._sampler.measure, "decision_reads")
    if env._trips is not None:
        env._trips.sample = timed(env._trips.sample, "trip_records")
    env._advance_one_second = timed(env._advance_one_second, "ticks_etc")
    rng = random.Random(0)
    c0 = clock()
    while env.agents:
        obs, _, _, _, infos = env.step(random_actions(env, infos, rng))
    total = clock() - c0
    env.close()
    inner = spent["sumo_step"] + spent["lane_reads"] + spent["trip_records"]
    spent["ticks_etc"] -= inner  # (the whole second was timed: keep what is left of it)
    spent["decision_python"] = total - spent["ticks_etc"] - inner - spent["decision_reads"]
    return {k: 1e6 * v / seconds for k, v in spent.items()} | {"total": 1e6 * total / seconds}


def run_step_cost(net: str, rou: str, begin: int, seconds: int) -> dict:
    """CPU µs of bare libsumo's ``simulationStep`` after different work between the steps.

    Blocks of 25 steps rotate through: nothing (``tight``), pure-Python arithmetic (~0.1 ms),
    Python allocations (~0.1 ms), and the per-second lane getters of ours (halting and CO2 of
    every incoming lane). The step itself is the same; what differs is what the work between
    the steps left in the CPU caches.
    """
    import libsumo
    from libsumo import _libsumo as raw

    env = make_ours(net, rou, begin, 10, True)  # only for its incoming lanes
    lanes = list(env._sampler.lanes)
    env.close()
    libsumo.start(["sumo", *base_sumo_args(net, rou, seed=0, time_to_teleport=-1, begin_seconds=begin)])
    junk: list = []

    def arithmetic():
        x = 0
        for i in range(3000):
            x += i * i

    def allocations():
        junk.clear()
        junk.extend([list(range(50)) for _ in range(200)])

    def getters():
        list(map(raw.lane_getLastStepHaltingNumber, lanes))
        list(map(raw.lane_getCO2Emission, lanes))

    work = {"tight": None, "python_arithmetic": arithmetic, "python_allocations": allocations, "lane_getters": getters}
    spent = dict.fromkeys(work, 0.0)
    count = dict.fromkeys(work, 0)
    t = begin
    for _ in range(100):  # warm-up: vehicles on the network
        t += 1
        raw.simulation_step(t)
    names = list(work)
    for block in range(max(4, (seconds - 100) // 25)):
        name = names[block % len(names)]
        fn = work[name]
        for _ in range(25):
            if fn is not None:
                fn()
            t += 1
            c0 = time.process_time()
            raw.simulation_step(t)
            spent[name] += time.process_time() - c0
            count[name] += 1
    libsumo.close()
    return {k: 1e6 * spent[k] / count[k] for k in work}


def worker_main(argv: list[str]) -> None:
    kind, name, seconds = argv[0], argv[1], int(argv[2])
    net, rou, begin = net_files(name)
    if kind == "bare_replay":
        out = run_bare_replay(net, rou, begin, seconds)
    elif kind == "ours":
        out = run_ours(net, rou, begin, seconds)
    elif kind == "ours_lean":
        out = run_ours(net, rou, begin, seconds, lean=True)
    elif kind == "ours_fast":
        out = run_ours(net, rou, begin, seconds, lean="fast")
    elif kind == "sumo_rl":
        out = run_sumo_rl(net, rou, begin, seconds)
    elif kind == "step_cost":
        out = run_step_cost(net, rou, begin, seconds)
    elif kind.startswith("profile_"):
        out = run_profile(net, rou, begin, seconds, kind[len("profile_") :])
    elif kind.startswith("vec_env"):
        out = run_vec_env(net, rou, seconds, int(kind[len("vec_env") :]))
    else:
        raise SystemExit(f"unknown kind {kind}")
    print(json.dumps(out))


def measure(kind: str, name: str, seconds: int, n_procs: int = 1) -> list[dict]:
    """Results of ``n_procs`` concurrent subprocesses running ``kind`` on net ``name``."""
    cmd = [sys.executable, os.path.abspath(__file__), "--worker", kind, name, str(seconds)]
    procs = [subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True) for _ in range(n_procs)]
    outs = [p.communicate()[0] for p in procs]
    for p in procs:
        if p.returncode:
            raise RuntimeError(f"{kind} on {name} failed (exit {p.returncode})")
    return [json.loads(o.strip().splitlines()[-1]) for o in outs]


def profile(names: list[str], seconds: int, rounds: int) -> None:
    """Print CPU µs per simulated second of each part of ours (defaults, lean, fast) beside the
    bare replay's step, medians over ``rounds`` alternated runs."""
    variants = ("default", "lean", "fast")
    print(f"CPU us per simulated second, median of {rounds}; load {os.getloadavg()[0]:.1f} at start")
    head = f"{'net':20s} {'variant':8s} " + " ".join(f"{p:>15s}" for p in (*PROFILE_PARTS, "total", "bare_step"))
    print(head)
    for n in names:
        runs: dict[str, list[dict]] = {v: [] for v in variants}
        bare = []
        for _ in range(rounds):
            (b,) = measure("bare_replay", n, seconds)
            bare.append(1e6 / b["cpu_rate"])
            for v in variants:
                runs[v].extend(measure(f"profile_{v}", n, seconds))
        for v in variants:
            med = [statistics.median(r[p] for r in runs[v]) for p in (*PROFILE_PARTS, "total")]
            print(f"{n:20s} {v:8s} " + " ".join(f"{m:15.1f}" for m in med) + f" {statistics.median(bare):15.1f}")
    print(f"load {os.getloadavg()[0]:.1f} at end")


def paired(samples: dict, a: str, b: str, key: str) -> tuple[float, float]:
    """(median of the per-round ratios a/b of ``key``, best a / best b)."""
    ra, rb = [s[key] for s in samples[a]], [s[key] for s in samples[b]]
    return statistics.median(x / y for x, y in zip(ra, rb)), max(ra) / max(rb)


def main() -> None:
    if len(sys.argv) > 1 and sys.argv[1] == "--worker":
        worker_main(sys.argv[2:])
        return
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=int, default=900, help="simulated seconds per episode")
    ap.add_argument("--rounds", type=int, default=3, help="interleaved repetitions")
    ap.add_argument("--nets", default=",".join(NET_NAMES), help="comma-separated subset of " + ", ".join(NET_NAMES))
    ap.add_argument("--kinds", default=",".join(KINDS), help="comma-separated subset of " + ", ".join(KINDS))
    ap.add_argument("--workers", action="store_true", help="also measure 1 -> 2 worker scaling")
    ap.add_argument(
        "--step-cost", action="store_true", help="only: bare SUMO step cost after different work between steps"
    )
    ap.add_argument(
        "--profile", action="store_true", help="only: where a simulated second of ours goes, beside the bare replay"
    )
    ap.add_argument("--out", default=os.path.join(ROOT, "results"))
    args = ap.parse_args()
    names = [n for n in args.nets.split(",") if n]
    kinds = [k for k in args.kinds.split(",") if k]
    bad = [n for n in names if n not in NET_NAMES] + [k for k in kinds if k not in KINDS]
    if bad:
        ap.error(f"unknown nets/kinds {bad}")
    sumo_rl_nets()
    if args.profile:
        profile(names, args.seconds, args.rounds)
        return
    if args.step_cost:
        print(f"CPU us per bare simulationStep after the work named, load {os.getloadavg()[0]:.1f}")
        for n in names:
            for _ in range(args.rounds):
                (res,) = measure("step_cost", n, args.seconds)
                print(f"{n:20s} " + "  ".join(f"{k} {v:6.1f}" for k, v in res.items()), flush=True)
        return
    samples: dict[str, dict[str, list[dict]]] = {n: {k: [] for k in kinds} for n in names}
    for r in range(args.rounds):
        for n in names:
            for k in kinds:
                (res,) = measure(k, n, args.seconds)
                samples[n][k].append(res)
                print(f"round {r + 1}/{args.rounds} {n:20s} {k:12s} {res['rate']:8.0f} sim-s/wall-s", flush=True)

    print(
        f"\n{args.seconds} s episodes, 3 s decisions, masked random actions, {args.rounds} rounds, cpu={os.cpu_count()}"
    )
    lights = {n: len(make_ours(*net_files(n), 10, True).possible_agents) for n in names}
    pairs = [(k, b) for b in ("bare_replay", "sumo_rl") for k in ("ours", "ours_lean", "ours_fast")]
    pairs = [(a, b) for a, b in pairs if a in kinds and b in kinds]
    # "cpu" (sim-s per CPU-s of the process: robust to other processes' load) decides the targets
    ratios: dict[str, dict[str, dict[str, tuple[float, float]]]] = {"cpu": {}, "wall": {}}
    for clock, key in (("cpu", "cpu_rate"), ("wall", "rate")):
        head = f"{'net':20s} {'lights':>6s} " + " ".join(f"{k:>11s}" for k in kinds)
        print(f"\n{head}   (median sim-s per {clock}-s)")
        for n in names:
            med = [statistics.median(s[key] for s in samples[n][k]) for k in kinds]
            print(f"{n:20s} {lights[n]:6d} " + " ".join(f"{m:11.0f}" for m in med))
        print(f"{clock + ' ratio (paired median / best)':32s} " + " ".join(f"{n:>19s}" for n in names))
        for a, b in pairs:
            cells = []
            for n in names:
                ratios[clock].setdefault(n, {})[f"{a}/{b}"] = paired(samples[n], a, b, key)
                cells.append("{:8.2f} / {:5.2f}".format(*ratios[clock][n][f"{a}/{b}"]))
            print(f"{a + ' / ' + b:32s} " + " ".join(f"{c:>19s}" for c in cells))
    per_light = {}
    if "ours" in kinds:
        for n in names:
            per_light[n] = statistics.median(s["python_us_per_light_decision"] for s in samples[n]["ours"])
        print(f"{'ours: Python CPU-us/light/decision':32s} " + " ".join(f"{per_light[n]:>19.0f}" for n in names))
        share = {n: statistics.median(s["step_share"] for s in samples[n]["ours"]) for n in names}
        print(f"{'ours: CPU share in simulationStep':32s} " + " ".join(f"{share[n]:>19.2f}" for n in names))

    workers = {}
    if args.workers:
        name = "single-intersection"
        for label, kind, nprocs in (
            ("vec env x1", "vec_env1", 1),
            ("vec env x2", "vec_env2", 1),
            ("processes x1", "ours", 1),
            ("processes x2", "ours", 2),
        ):
            tries, details = [], []
            for _ in range(args.rounds):
                results = measure(kind, name, args.seconds, nprocs)
                tries.append(sum(r["rate"] for r in results))
                details.extend(r for r in results if "wall_us_per_step" in r)
            workers[label] = tries
            line = f"workers {label:14s} aggregate sim-s/wall-s: " + " ".join(f"{x:.0f}" for x in tries)
            if details:  # where a vec-env step's wall time goes
                wall = statistics.median(d["wall_us_per_step"] for d in details)
                parent = statistics.median(d["parent_cpu_us_per_step"] for d in details)
                worker = statistics.median(w for d in details for w in d["worker_cpu_us_per_step"])
                line += f"  (per step: wall {wall:.0f} us, parent CPU {parent:.0f} us, worker CPU {worker:.0f} us)"
            print(line, flush=True)

    print("\ntargets (issue 13; CPU-time ratios, paired median / best): ours >= 0.75 x bare replay (all nets),")
    print(
        ">= 1.5 x sumo-rl (multi-light nets), per-light Python time <= 1.2 x single-intersection's,"
        " 2 workers >= 1.7 x 1"
    )

    def verdict(ok: bool) -> str:
        return "met" if ok else "NOT met"

    cpu_ratios = ratios["cpu"]
    for n in names:
        if "ours/bare_replay" in cpu_ratios[n]:
            m, b = cpu_ratios[n]["ours/bare_replay"]
            print(f"  {n:20s} ours / bare_replay {m:5.2f} / {b:5.2f} >= {TARGET_BARE}: {verdict(m >= TARGET_BARE)}")
        if "ours/sumo_rl" in cpu_ratios[n] and lights[n] > 1:
            m, b = cpu_ratios[n]["ours/sumo_rl"]
            print(
                f"  {n:20s} ours / sumo_rl     {m:5.2f} / {b:5.2f} >= {TARGET_SUMO_RL}: {verdict(m >= TARGET_SUMO_RL)}"
            )
    if "single-intersection" in per_light:
        base = per_light["single-intersection"]
        for n in ("grid4x4", "cologne8"):
            if n in per_light:
                q = per_light[n] / base
                print(
                    f"  {n:20s} per-light Python time / single-intersection's {q:5.2f} <= {TARGET_FLAT}: "
                    + verdict(q <= TARGET_FLAT)
                )
    for one, two in (("vec env x1", "vec env x2"), ("processes x1", "processes x2")):
        if one in workers:
            q = statistics.median(workers[two]) / statistics.median(workers[one])
            print(f"  {two:20s} / {one}: {q:5.2f} >= {TARGET_WORKERS}: {verdict(q >= TARGET_WORKERS)}")

    from forl_ma.utils import write_csv_atomic, write_json_atomic

    rows = [
        {"net": n, "kind": k, "median_sim_s_per_wall_s": round(statistics.median(s["rate"] for s in v), 1)}
        for n in names
        for k, v in samples[n].items()
    ]
    write_json_atomic(
        os.path.join(args.out, "tsc_throughput.json"),
        {
            "seconds": args.seconds,
            "rounds": args.rounds,
            "samples": samples,
            "ratios": ratios,
            "python_us_per_light_decision": per_light,
            "workers": workers,
            "cpu_count": os.cpu_count(),
            "load_avg_at_end": os.getloadavg(),
        },
    )
    write_csv_atomic(os.path.join(args.out, "tsc_throughput.csv"), rows)
    print(f"\nwrote {args.out}/tsc_throughput.json and .csv")


if __name__ == "__main__":
    main()
