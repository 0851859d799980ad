"""Simulated seconds per wall second of the traffic-signal envs (issue 3, item 6).

Random actions, 3 s decisions, on sumo-rl's ``single-intersection`` network and routes:

- ``bare_static``   bare libsumo stepping the same simulation 1 s at a time, SUMO's own
                    static program, nothing read (the floor the CEO quoted);
- ``bare_random``   bare libsumo, 1 s steps, random green every 3 s with 2 s yellow and 5 s
                    min green set by ``setRedYellowGreenState``, nothing read (the floor for
                    the same *traffic* as the random-action envs: random switching makes
                    longer queues, and SUMO itself slower);
- ``bare_replay``   bare libsumo stepping *exactly* the simulation ``ours`` makes: the light
                    states of an untimed ``ours`` episode (same seed, same random actions)
                    replayed second by second (set only when they change), nothing read —
                    the floor of our env on identical traffic;
- ``ours``          ``tsc_v0`` with defaults (``co2="all"``: network CO2 every second) but
                    yellow 2 s / min green 5 s / no teleports, to match sumo-rl's dynamics;
- ``ours_no_co2``   the same with ``co2="none"`` (no emission model: like sumo-rl's default);
- ``ours_lean``     ``co2="none", vehicle_records=False`` (no CO2, no tripinfo device: the same
                    simulation work as sumo-rl, which computes neither);
- ``sumo_rl``       ``sumo_rl.SumoEnvironment(single_agent=True, delta_time=3)`` as a new user
                    gets it (TraCI); ``sumo_rl_libsumo`` the same with ``LIBSUMO_AS_TRACI=1``;
- ``bare_replay_sumo_rl``  bare libsumo stepping *exactly* the simulation ``sumo_rl_libsumo``
                    makes (its SUMO options, its light states second by second): sumo-rl's
                    own floor, i.e. the most any env could reach on sumo-rl's traffic.

Random actions: uniform over the allowed greens (``info["action_mask"]``) with Python's
``random`` for our env, ``action_space.sample()`` for sumo-rl (which ignores a change that its
min-green rule forbids) — the same switching rule (2 s yellow, 5 s min green, 3 s decisions).

Every measurement runs in a fresh subprocess (libsumo: one simulation per process); the
configurations are interleaved over ``--rounds`` rounds and the median is reported, with
the two ratios ours / sumo_rl and bare / ours. Also ``grid_v0`` (4 lights, its own demand), two
RESCO maps from sumo-rl's package through ``tsc_v0`` (``resco_cologne1``, ``resco_ingolstadt1``:
their own routes from the ``begin`` of their ``.sumocfg``, the network's yellow, 3600 s)
and the aggregate throughput of 1, 2 and 4 concurrent worker processes each running ``ours``:
the sum of their in-loop rates (steady state) and simulated seconds over the wall time incl.
interpreter start and SUMO load (bounded by the machine's cores).

sumo-rl is installed only for this benchmark, with ``pip install --no-deps --target``
into ``--sumo-rl-dir`` (default ``~/.cache/forl_ma/sumo_rl``); it is never a dependency.

Usage:  ``python benchmarks/tsc_throughput.py [--seconds 3600] [--rounds 7]`` (about 12 min here:
sumo-rl on TraCI runs at ~80 sim-s per wall-s; ``--kinds`` without ``sumo_rl`` takes ~2 min).
Writes ``results/tsc_throughput.json`` and ``.csv``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

from forl_ma.envs.tsc.sumo_command import base_sumo_args

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DEFAULT_SRL_DIR = os.path.expanduser("~/.cache/forl_ma/sumo_rl")
KINDS = (
    "bare_static",
    "bare_random",
    "bare_replay",
    "ours",
    "ours_no_co2",
    "ours_lean",
    "sumo_rl",
    "sumo_rl_libsumo",
    "bare_replay_sumo_rl",
    "grid_v0",
    "resco_cologne1",
    "resco_ingolstadt1",
)
GRID_SECONDS = 900  # grid_v0 under random actions jams (slow SUMO): a shorter run suffices


def ensure_sumo_rl(target: str) -> str:
    """Install sumo-rl (no dependencies; they are ours already) into ``target``."""
    if not os.path.isdir(os.path.join(target, "sumo_rl")):
        os.makedirs(target, exist_ok=True)
        subprocess.run(
            [sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", target, "sumo-rl==1.4.5"],
            check=True,
        )
    return target


def nets(srl_dir: str) -> tuple[str, str]:
    d = os.path.join(srl_dir, "sumo_rl", "nets", "single-intersection")
    return os.path.join(d, "single-intersection.net.xml"), os.path.join(d, "single-intersection.rou.xml")


# ----------------------------------------------------------------------------- workers
def start_bare(libsumo, net: str, rou: str) -> None:
    """The bare simulations' SUMO: the env's options (seed 0, no logs, no teleports)."""
    libsumo.start(["sumo", *base_sumo_args(net, rou, seed=0, time_to_teleport=-1)])


def run_bare(net: str, rou: str, seconds: int, random_control: bool) -> float:
    import random

    import libsumo

    sys.path.insert(0, ROOT)
    from forl_ma.envs.tsc.signal_rules import PhaseClock, is_green_phase  # the env's own rule

    start_bare(libsumo, net, rou)
    tls = libsumo.trafficlight.getIDList()[0]
    logic = libsumo.trafficlight.getAllProgramLogics(tls)[0]
    greens = [p.state for p in logic.phases if is_green_phase(p.state)]
    clock = PhaseClock(greens, yellow=2, all_red=0, green=0)
    rng = random.Random(0)
    since = 0  # seconds the green has been shown (negative during the yellow)
    t0 = time.perf_counter()
    for t in range(seconds):
        if random_control:
            if t % 3 == 0 and not clock.in_transition and since >= 5:
                started = clock.decide(rng.randrange(len(greens)))
                if started:
                    since = -int(started)
            libsumo.trafficlight.setRedYellowGreenState(tls, clock.tick())
            since += 1
        libsumo.simulationStep(t + 1)
    el = time.perf_counter() - t0
    libsumo.close()
    return seconds / el


def record_signal_states(net: str, rou: str, seconds: int) -> list[str]:
    """The light's state in every simulated second of ``run_ours``'s episode (untimed): the
    same seed and random actions, so ``bare_replay`` steps exactly the same traffic."""
    states: list[str] = []
    run_ours(
        net,
        rou,
        seconds,
        "none",
        records=False,
        listener=lambda env: states.append(env.conn.trafficlight.getRedYellowGreenState(env.agents[0])),
    )
    return states


def replay(api, states: list[str]) -> float:
    """Step the started simulation ``api`` (libsumo, or traci as libsumo) one second at a time,
    setting the light's recorded state only when it changes; nothing read. Sim-s per wall-s."""
    tls = api.trafficlight.getIDList()[0]
    shown = None
    t0 = time.perf_counter()
    for t, state in enumerate(states):
        if state != shown:
            shown = state
            api.trafficlight.setRedYellowGreenState(tls, shown)
        api.simulationStep(t + 1)
    el = time.perf_counter() - t0
    api.close()
    return len(states) / el


def run_bare_replay(net: str, rou: str, seconds: int) -> float:
    """Bare libsumo stepping the simulation our env makes: the recorded signal states."""
    import libsumo

    states = record_signal_states(net, rou, seconds)
    start_bare(libsumo, net, rou)
    return replay(libsumo, states)


def resco_files(srl_dir: str, name: str) -> tuple[str, str, int]:
    """(net, routes, begin [s]) of a RESCO map shipped in sumo-rl's package (``nets/RESCO``)."""
    import xml.etree.ElementTree as ET

    d = os.path.join(srl_dir, "sumo_rl", "nets", "RESCO", name)
    begin = ET.parse(os.path.join(d, f"{name}.sumocfg")).getroot().find("time/begin").get("value")
    return os.path.join(d, f"{name}.net.xml"), os.path.join(d, f"{name}.rou.xml"), int(float(begin))


def run_ours(
    net: str,
    rou: str,
    seconds: int,
    co2: str,
    env_name: str = "tsc_v0",
    records: bool = True,
    listener=None,
    begin: int = 0,
) -> float:
    import random

    sys.path.insert(0, ROOT)
    from forl_ma.envs import registry

    if env_name == "tsc_v0" and begin:  # a RESCO map: its own timings (network yellow, no min green)
        env = registry.make_parallel_env(
            "tsc_v0",
            net_file=net,
            route_file=rou,
            episode_seconds=seconds,
            begin_seconds=begin,
            co2=co2,
            vehicle_records=records,
        )
    elif env_name == "tsc_v0":
        env = registry.make_parallel_env(
            "tsc_v0",
            net_file=net,
            route_file=rou,
            episode_seconds=seconds,
            yellow_time=2,
            min_green=5,
            time_to_teleport=-1,
            co2=co2,
            vehicle_records=records,
        )
    else:
        env = registry.make_parallel_env(env_name, episode_seconds=seconds, co2=co2)
    if listener is not None:
        env.add_step_listener(listener)
    obs, infos = env.reset(seed=0)
    rng = random.Random(0)
    t0 = time.perf_counter()
    while env.agents:
        acts = {}
        for a in env.agents:
            m = infos[a].get("action_mask")
            n = env.action_space(a).n
            acts[a] = rng.randrange(n) if m is None else rng.choice([i for i in range(n) if m[i]])
        obs, r, te, tr, infos = env.step(acts)
    el = time.perf_counter() - t0
    env.close()
    return seconds / el


def run_sumo_rl(net: str, rou: str, seconds: int, srl_dir: str, use_libsumo: bool, record=None) -> float:
    """sumo-rl's env with random actions; ``record(api)`` (libsumo only; ``api`` is sumo-rl's
    ``env.sumo``) is called after every SUMO step it makes, untimed runs only (to record its
    light states)."""
    if use_libsumo:
        os.environ["LIBSUMO_AS_TRACI"] = "1"
    if "SUMO_HOME" not in os.environ:  # sumo-rl insists on it; the eclipse-sumo wheel knows it
        from sumo import SUMO_HOME

        os.environ["SUMO_HOME"] = SUMO_HOME
    sys.path.insert(0, srl_dir)
    from sumo_rl import SumoEnvironment

    env = SumoEnvironment(
        net_file=net,
        route_file=rou,
        single_agent=True,
        use_gui=False,
        num_seconds=seconds,
        delta_time=3,
        yellow_time=2,
        min_green=5,
        sumo_seed=0,
        sumo_warnings=False,
    )
    env.reset(seed=0)
    env.action_space.seed(0)
    if record is not None:  # env.sumo: the traci module, libsumo's functions copied into it
        step = env.sumo.simulationStep

        def recording_step(*args):
            step(*args)
            record(env.sumo)

        env.sumo.simulationStep = recording_step
    t0 = time.perf_counter()
    done = False
    while not done:
        _, _, term, trunc, _ = env.step(env.action_space.sample())
        done = term or trunc
    el = time.perf_counter() - t0
    if record is not None:
        env.sumo.simulationStep = step
    env.close()
    return seconds / el


def run_bare_replay_sumo_rl(net: str, rou: str, seconds: int, srl_dir: str) -> float:
    """Bare libsumo stepping the simulation sumo-rl (libsumo) makes: its light states recorded
    in an untimed run, replayed with its SUMO command line and its libsumo, 1 s steps."""
    os.environ["LIBSUMO_AS_TRACI"] = "1"
    import traci  # with LIBSUMO_AS_TRACI, traci is libsumo's functions under traci's name

    states: list[str] = []
    cmds: list[list[str]] = []
    start = traci.start

    def capturing_start(cmd, *args, **kwargs):  # sumo-rl's own SUMO command line
        cmds.append(list(cmd))
        return start(cmd, *args, **kwargs)

    traci.start = capturing_start
    run_sumo_rl(
        net,
        rou,
        seconds,
        srl_dir,
        True,
        record=lambda ls: states.append(ls.trafficlight.getRedYellowGreenState(ls.trafficlight.getIDList()[0])),
    )
    traci.start = start
    traci.start(cmds[-1])
    return replay(traci, states[:seconds])


def worker_main(argv: list[str]) -> None:
    kind, seconds = argv[0], int(argv[1])
    net, rou, srl = argv[2], argv[3], argv[4]
    if kind == "bare_static":
        v = run_bare(net, rou, seconds, False)
    elif kind == "bare_random":
        v = run_bare(net, rou, seconds, True)
    elif kind == "bare_replay":
        v = run_bare_replay(net, rou, seconds)
    elif kind == "ours":
        v = run_ours(net, rou, seconds, "all")
    elif kind == "ours_lean":
        v = run_ours(net, rou, seconds, "none", records=False)
    elif kind == "ours_workers":
        v = run_ours(net, rou, seconds, "all")
    elif kind == "ours_no_co2":
        v = run_ours(net, rou, seconds, "none")
    elif kind == "sumo_rl":
        v = run_sumo_rl(net, rou, seconds, srl, False)
    elif kind == "sumo_rl_libsumo":
        v = run_sumo_rl(net, rou, seconds, srl, True)
    elif kind == "bare_replay_sumo_rl":
        v = run_bare_replay_sumo_rl(net, rou, seconds, srl)
    elif kind in ("grid_v0", "intersection_v0", "arterial_v0"):
        v = run_ours("", "", min(seconds, GRID_SECONDS), "all", env_name=kind)
    elif kind.startswith("resco_"):
        r_net, r_rou, begin = resco_files(srl, kind[len("resco_") :])
        v = run_ours(r_net, r_rou, seconds, "all", begin=begin)
    else:
        raise SystemExit(f"unknown kind {kind}")
    print(json.dumps({"sim_s_per_wall_s": v}))


def measure(kind: str, seconds: int, net: str, rou: str, srl: str, n_procs: int = 1) -> float | tuple[float, float]:
    """Sim-s per wall-s of one subprocess running ``kind`` (timed inside it: no interpreter start,
    no SUMO load); with ``n_procs > 1`` concurrent ones, ``(Σ of their in-loop rates, n · seconds /
    wall time incl. start-up)``."""
    cmd = [sys.executable, os.path.abspath(__file__), "--worker", kind, str(seconds), net, rou, srl]
    t0 = time.perf_counter()
    procs = [subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True) for _ in range(n_procs)]
    outs = [p.communicate()[0] for p in procs]
    wall = time.perf_counter() - t0
    for p in procs:
        if p.returncode:
            raise RuntimeError(f"{kind} worker failed")
    rates = [json.loads(o.strip().splitlines()[-1])["sim_s_per_wall_s"] for o in outs]
    if n_procs == 1:
        return rates[0]
    return sum(rates), n_procs * seconds / wall


def main() -> None:
    if len(sys.argv) > 1 and sys.argv[1] == "--worker":
        worker_main(sys.argv[2:])
        return
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=int, default=3600, help="simulated seconds per run")
    ap.add_argument("--rounds", type=int, default=7, help="interleaved repetitions (median and best reported)")
    ap.add_argument("--sumo-rl-dir", default=DEFAULT_SRL_DIR)
    ap.add_argument("--skip-workers", action="store_true", help="skip the 1/2/4 worker-process figure")
    ap.add_argument("--kinds", default=",".join(KINDS), help="comma-separated subset of: " + ", ".join(KINDS))
    ap.add_argument("--out", default=os.path.join(ROOT, "results"))
    args = ap.parse_args()

    srl = ensure_sumo_rl(args.sumo_rl_dir)
    net, rou = nets(srl)
    kinds = [k.strip() for k in args.kinds.split(",") if k.strip()]
    unknown = [k for k in kinds if k not in KINDS]
    if unknown:
        ap.error(f"unknown kinds {unknown}; known: {', '.join(KINDS)}")
    samples: dict[str, list[float]] = {k: [] for k in kinds}
    for r in range(args.rounds):
        for k in kinds:
            samples[k].append(measure(k, args.seconds, net, rou, srl))
            print(f"round {r + 1}/{args.rounds} {k:16s} {samples[k][-1]:8.0f} sim-s/wall-s", flush=True)
    med = {k: statistics.median(v) for k, v in samples.items()}
    rows = [
        {"config": k, "median_sim_s_per_wall_s": round(med[k], 1), "samples": " ".join(f"{x:.0f}" for x in samples[k])}
        for k in kinds
    ]
    workers = {}
    if not args.skip_workers:
        for n in (1, 2, 4):
            tries = []
            for _ in range(args.rounds):  # best of the rounds, like the ratios' second statistic
                if n == 1:  # one process alone: the same two figures
                    t0 = time.perf_counter()
                    rate = measure("ours_workers", args.seconds, net, rou, srl)
                    tries.append((rate, args.seconds / (time.perf_counter() - t0)))
                else:
                    tries.append(measure("ours_workers", args.seconds, net, rou, srl, n_procs=n))
            workers[n] = max(tries)
            rows.append(
                {
                    "config": f"ours x{n} worker processes, best aggregate (in-loop / incl. start-up)",
                    "median_sim_s_per_wall_s": round(workers[n][0], 1),
                    "samples": f"{workers[n][1]:.0f}",
                }
            )
    pairs = [
        ("ours", "sumo_rl"),
        ("ours_lean", "sumo_rl"),
        ("ours", "sumo_rl_libsumo"),
        ("ours_lean", "sumo_rl_libsumo"),
        ("bare_static", "ours"),
        ("bare_random", "ours"),
        ("bare_random", "ours_no_co2"),
        ("bare_random", "ours_lean"),
        ("bare_static", "ours_lean"),
        ("bare_replay", "ours"),
        ("bare_replay", "ours_lean"),
        ("bare_replay_sumo_rl", "sumo_rl_libsumo"),
        ("bare_replay", "sumo_rl_libsumo"),
    ]
    # ratios paired within each round (the machine's load drifts between rounds), then median
    ratios = {
        f"{a} / {b}": statistics.median(x / y for x, y in zip(samples[a], samples[b]))
        for a, b in pairs
        if a in samples and b in samples
    }
    # best of the rounds (the least-disturbed run of each kind, as timeit reports): on a shared
    # VM whose speed drifts within a round this is the steadier statistic
    best = {k: max(v) for k, v in samples.items()}
    best_ratios = {f"{a} / {b}": best[a] / best[b] for a, b in pairs if a in samples and b in samples}
    print(f"\nsingle-intersection (sumo-rl), {args.seconds} s, 3 s decisions, random actions, cpu={os.cpu_count()}")
    print(f"{'config':58s} {'sim-s/wall-s':>12s}  samples")
    for row in rows:
        print(f"{row['config']:58s} {row['median_sim_s_per_wall_s']:12.0f}  {row['samples']}")
    print(f"\n{'ratio':40s} {'paired median':>13s} {'best of rounds':>15s}")
    for k, v in ratios.items():
        print(f"{k:40s} {v:12.2f}x {best_ratios[k]:14.2f}x")
    # the two targets, and the bound the first one runs into
    targets = [
        ("ours / sumo_rl_libsumo", ">=", 2.0),
        ("ours / sumo_rl", ">=", 2.0),
        ("bare_replay / ours", "<=", 1.5),
        ("bare_replay / ours_lean", "<=", 1.5),
    ]
    print("\ntargets (issue 3): ours >= 2x sumo-rl, bare libsumo on the same traffic <= 1.5x ours")
    for k, op, bound in targets:
        if k in ratios:
            met = [(r >= bound if op == ">=" else r <= bound) for r in (ratios[k], best_ratios[k])]
            print(
                f"  {k:30s} {ratios[k]:6.2f}x / {best_ratios[k]:6.2f}x  {op} {bound:g}: "
                + " / ".join("met" if m else "NOT met" for m in met)
            )
    k = "bare_replay_sumo_rl / sumo_rl_libsumo"
    if k in ratios:
        print(
            f"  sumo-rl's floor (bare libsumo replaying sumo-rl's own simulation, nothing read): "
            f"{ratios[k]:.2f}x / {best_ratios[k]:.2f}x sumo-rl (libsumo); no env can be faster than its floor"
        )
    sys.path.insert(0, ROOT)
    from forl_ma.utils import write_csv_atomic, write_json_atomic

    write_json_atomic(
        os.path.join(args.out, "tsc_throughput.json"),
        {
            "seconds": args.seconds,
            "rounds": args.rounds,
            "samples": samples,
            "median": med,
            "workers": workers,
            "ratios": ratios,
            "best": best,
            "best_ratios": best_ratios,
            "cpu_count": os.cpu_count(),
            "load_avg_at_end": os.getloadavg(),
        },
    )
    write_csv_atomic(os.path.join(args.out, "tsc_throughput.csv"), rows)
    print(f"\nwrote {args.out}/tsc_throughput.json and .csv")


if __name__ == "__main__":
    main()
