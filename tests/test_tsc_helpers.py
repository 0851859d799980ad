"""Shared helpers for the traffic-signal tests (no tests here; named test_tsc_* to sit with them)."""

from __future__ import annotations

import os

HERE = os.path.dirname(os.path.abspath(__file__))
SUMO_RL = os.path.join(HERE, "data", "sumo_rl")
SINGLE_NET = os.path.join(SUMO_RL, "single-intersection", "single-intersection.net.xml")
SINGLE_ROU = os.path.join(SUMO_RL, "single-intersection", "single-intersection.rou.xml")
GRID2_NET = os.path.join(SUMO_RL, "2x2grid", "2x2.net.xml")
GRID2_ROU = os.path.join(SUMO_RL, "2x2grid", "2x2.rou.xml")


def pid_alive(pid: int) -> bool:
    """Whether process ``pid`` exists and is not a zombie."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().split(")")[-1].split()[0] != "Z"
    except FileNotFoundError:
        return False
