"""Train on 20 SUMO networks nobody here made, from the CLI, and print what happened.

The 14 networks of sumo-rl (when the ``sumo-rl`` package is installed; its ``nets/`` folder is
found without importing it, which would need ``SUMO_HOME``) and the 6 traffic-light scenarios
of SUMO's own ``tools/game`` (shipped in the ``eclipse-sumo`` wheel under ``sumo/tools/game``).
Each is trained for a few thousand steps with

    forl-ma train --env tsc_v0 --env-kwargs '{"net_file": …, "route_file": …, "begin_seconds": …}' …

in its own process, with the network's own yellow durations (several are longer than the 3 s
decision step, so the lights report action masks and the learners must honour them). A network
whose lights have different observation or action spaces trains one shared policy per group
of identical spaces (``RunConfig.groups``, automatic by default); without that grouping the
trainer stops with a "different spaces" error, which the table shows.

Printed: one row per network: agents (lights), groups (of identical spaces, as automatic
grouping forms them), steps trained (from the run folder's ``run.json``), errors (the last
line of the trainer's error output, or "none").

Begin/end seconds come from the scenario's ``.sumocfg`` (RESCO's cologne maps start at 25200 s,
ingolstadt at 57600 s); extra route files of a scenario go in as additional files; its
additional light programs, POIs and GUI files are left out (the env controls the lights).

    nice -n 10 python benchmarks/foreign_nets.py                      # all 20, 2,048 steps each
    nice -n 10 python benchmarks/foreign_nets.py --nets 2x2grid cross --timesteps 4096

Not a CI test: it needs sumo-rl and minutes per network.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from forl_ma.agents.groups import group_agents
from forl_ma.envs import tsc_v0

#: sumo-rl's nets: name → (net file, route file) relative to its ``nets/`` folder (the route
#: file its own examples use where a folder holds several); RESCO's times from their .sumocfg
SUMO_RL_NETS = {
    "single-intersection": (
        "single-intersection/single-intersection.net.xml",
        "single-intersection/single-intersection.rou.xml",
    ),
    "2way-single-intersection": (
        "2way-single-intersection/single-intersection.net.xml",
        "2way-single-intersection/single-intersection-vhvh.rou.xml",
    ),
    "2x2grid": ("2x2grid/2x2.net.xml", "2x2grid/2x2.rou.xml"),
    "3x3grid": ("3x3grid/3x3Grid2lanes.net.xml", "3x3grid/routes14000.rou.xml"),
    "4x4-Lucas": ("4x4-Lucas/4x4.net.xml", "4x4-Lucas/4x4c1c2c1c2.rou.xml"),
    "4x4loop": ("4x4loop/4x4loop.net.xml", "4x4loop/4x4loop.rou.xml"),
    **{
        f"RESCO {name}": (f"RESCO/{name}/{name}.sumocfg", None)
        for name in (
            "grid4x4",
            "arterial4x4",
            "cologne1",
            "cologne3",
            "cologne8",
            "ingolstadt1",
            "ingolstadt7",
            "ingolstadt21",
        )
    },
}
#: SUMO's tools/game scenarios (kuehne's config ships disabled: ``kuehne.sumocfg.disabled``)
GAME_SCENARIOS = {
    "cross": "cross.sumocfg",
    "grid6": "grid6.sumocfg",
    "corridor": "corridor.sumocfg",
    "square": "square.sumocfg",
    "kuehne": "kuehne.sumocfg.disabled",
    "A10KW": "A10KW.sumocfg",
}


@dataclass
class Scenario:
    """One network to train on: files and times as ``tsc_v0`` takes them."""

    name: str
    net_file: str
    route_file: str
    extra_routes: tuple[str, ...] = ()
    begin_seconds: int = 0
    end_seconds: int | None = None

    def env_kwargs(self, episode_cap: int) -> dict:
        span = (self.end_seconds - self.begin_seconds) if self.end_seconds else episode_cap
        kwargs: dict = {
            "net_file": self.net_file,
            "route_file": self.route_file,
            "begin_seconds": self.begin_seconds,
            "episode_seconds": int(max(60, min(span, episode_cap))),
        }
        if self.extra_routes:
            kwargs["additional_files"] = list(self.extra_routes)
        return kwargs


def sumo_rl_nets_folder() -> Path | None:
    """sumo-rl's ``nets/`` folder, or None when sumo-rl is not installed (not imported)."""
    spec = importlib.util.find_spec("sumo_rl")
    if spec is None or not spec.submodule_search_locations:
        return None
    return Path(list(spec.submodule_search_locations)[0]) / "nets"


def sumo_game_folder() -> Path | None:
    """SUMO's ``tools/game`` folder in the eclipse-sumo wheel, or None when not shipped."""
    spec = importlib.util.find_spec("sumo")
    if spec is None or spec.origin is None:
        return None
    folder = Path(spec.origin).parent / "tools" / "game"
    return folder if folder.is_dir() else None


def read_sumocfg(path: Path, name: str) -> Scenario:
    """Net, route files and begin/end of a ``.sumocfg`` (paths relative to its folder)."""
    root = ET.parse(path).getroot()

    def value(tag: str) -> str | None:
        node = root.find(f".//{tag}")
        return None if node is None else node.get("value")

    routes = [str(path.parent / r.strip()) for r in (value("route-files") or "").split(",") if r.strip()]
    if not routes:  # (square: its routes are among the additional files)
        routes = [str(path.parent / a.strip()) for a in (value("additional-files") or "").split(",") if ".rou." in a]
    end = value("end")
    return Scenario(
        name=name,
        net_file=str(path.parent / str(value("net-file"))),
        route_file=routes[0],
        extra_routes=tuple(routes[1:]),
        begin_seconds=int(float(value("begin") or 0)),
        end_seconds=None if end is None else int(float(end)),
    )


def scenarios(names: list[str] | None) -> tuple[list[Scenario], list[str]]:
    """The scenarios found (in the order of the issue), and notes on what was not found."""
    found, notes = [], []
    nets = sumo_rl_nets_folder()
    if nets is None:
        notes.append("sumo-rl is not installed: its 14 networks are skipped (pip install sumo-rl)")
    else:
        for name, (net, route) in SUMO_RL_NETS.items():
            if net.endswith(".sumocfg"):
                found.append(read_sumocfg(nets / net, name))
            else:
                found.append(Scenario(name, str(nets / net), str(nets / str(route))))
    game = sumo_game_folder()
    if game is None:
        notes.append("SUMO's tools/game scenarios are not shipped with this SUMO installation")
    else:
        for name, cfg in GAME_SCENARIOS.items():
            if (game / cfg).is_file():
                found.append(read_sumocfg(game / cfg, f"game {name}"))
            else:
                notes.append(f"game {name}: {cfg} not shipped")
    if names:  # in the order given
        by_name = {key: s for s in found for key in (s.name, s.name.split(" ", 1)[-1])}
        notes += [f"{n}: unknown network" for n in names if n not in by_name]
        found = [by_name[n] for n in names if n in by_name]
    return found, notes


def describe(scenario: Scenario) -> tuple[int | str, int | str]:
    """(agents, groups of identical spaces) without starting SUMO."""
    try:
        env = tsc_v0.parallel_env(**scenario.env_kwargs(3600))
    except Exception as exc:  # noqa: BLE001 - reported in the table
        return "?", f"? ({type(exc).__name__})"
    try:
        return len(env.possible_agents), len(group_agents(env))
    finally:
        env.close()


def train_one(scenario: Scenario, out: Path, timesteps: int, episode_cap: int, timeout_s: float) -> dict:
    """Train ``scenario`` with ``forl-ma train`` in a child process; the table row."""
    run = out / scenario.name.replace(" ", "_")
    cmd = [
        sys.executable,
        "-m",
        "forl_ma.cli",
        "train",
        "--env",
        "tsc_v0",
        "--env-kwargs",
        json.dumps(scenario.env_kwargs(episode_cap)),
        "--timesteps",
        str(timesteps),
        "--n-envs",
        "1",
        "--algo-kwargs",
        json.dumps({"n_steps": 64, "batch_size": 64, "n_epochs": 2}),
        "--horizon",
        "3",
        "--out",
        str(run),
        "--overwrite",
    ]
    t0 = time.time()
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s, check=False)
        error = "none" if proc.returncode == 0 else _last_error(proc.stderr or proc.stdout)
    except subprocess.TimeoutExpired:
        error = f"timeout after {timeout_s:.0f} s"
    record = run / "run.json"
    steps = json.loads(record.read_text()).get("timesteps", 0) if record.is_file() else 0
    return {"steps": steps, "error": error, "wall_s": time.time() - t0}


def _last_error(text: str) -> str:
    lines = [ln.strip() for ln in text.strip().splitlines() if ln.strip()]
    line = lines[-1] if lines else "failed without output"
    return line if len(line) <= 160 else line[:157] + "..."


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--nets", nargs="*", help="only these (names as in the table, e.g. 2x2grid cologne8 cross)")
    parser.add_argument("--timesteps", type=int, default=2048, help="agent steps to train per network")
    parser.add_argument("--episode-seconds", type=int, default=600, help="episode length cap [s]")
    parser.add_argument(
        "--timeout", type=float, default=3600, help="per network [s] (A10KW, 3x3grid: minutes when loaded)"
    )
    parser.add_argument("--out", type=Path, default=None, help="run folders (default: a temporary folder)")
    args = parser.parse_args(argv)
    found, notes = scenarios(args.nets)
    out = args.out or Path(tempfile.mkdtemp(prefix="foreign_nets_"))
    out.mkdir(parents=True, exist_ok=True)
    for note in notes:
        print(f"note: {note}")
    print(f"run folders in {out}; uptime: {os.getloadavg()[0]:.1f} (1-min load)")
    header = f"{'net':<28} {'agents':>6} {'groups':>6} {'steps':>7} {'wall s':>7}  errors"
    print(header)
    print("-" * len(header))
    failures = 0
    for sc in found:
        agents, groups = describe(sc)
        row = train_one(sc, out, args.timesteps, args.episode_seconds, args.timeout)
        failures += row["error"] != "none"
        print(
            f"{sc.name:<28} {agents!s:>6} {groups!s:>6} {row['steps']:>7} {row['wall_s']:>7.0f}  {row['error']}",
            flush=True,
        )
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
