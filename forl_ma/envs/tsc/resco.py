"""The RESCO benchmark's scenarios (Ault & Sharon 2021) as named ``tsc_v0`` scenarios.

``tsc_v0.parallel_env(scenario="resco_cologne8")`` builds the env on RESCO's cologne8 network
with the settings of RESCO's own scenario definitions (``resco_benchmark/config/map_config.py``
of https://github.com/Pi-Star-Lab/RESCO): the route file, the simulation's begin time,
the episode length (RESCO's ``end_time - start_time``), the decision period (RESCO's
``step_length``) with its yellow (``yellow_length``), and SUMO's teleports switched off
(RESCO runs SUMO with ``--time-to-teleport -1``). Every setting can be overridden by a keyword
(``scenario="resco_grid4x4", delta_t=5``).

====================================  =========  ===========  =======  ======
scenario                              begin [s]  episode [s]  delta_t  yellow
====================================  =========  ===========  =======  ======
``resco_grid4x4``                     0          3600         10       3
``resco_arterial4x4``                 0          3600         5        2
``resco_cologne1`` / ``3`` / ``8``    25200      3600         10       3
``resco_ingolstadt1`` / ``7`` / ``21`` 57600      3600         10       3
====================================  =========  ===========  =======  ======

RESCO cycles grid4x4 and arterial4x4 through several route files (``_1``, ``_2``, ...); the
sumo-rl package ships only the first, which is the one used here. The network and route files
are read from the installed ``sumo-rl`` package (``pip install "forl-ma[resco]"``), not copied
into this one; its folder is found without importing ``sumo_rl`` (which needs ``SUMO_HOME``).

Why the begin time matters: the cologne and ingolstadt routes start at 7:00 and 16:00. Run
from second 0 for an hour, such an episode inserts no vehicle and reports 0.0 s waiting; the
env warns when that happens (:class:`~forl_ma.envs.tsc.insertion.EmptyEpisodeWarning`).
"""

from __future__ import annotations

import importlib.util
import os
from dataclasses import dataclass
from typing import Any

__all__ = ["RESCO_EXTRA", "RESCO_SCENARIOS", "RescoScenario", "resco_settings", "sumo_rl_nets"]

#: The optional extra that installs the package holding RESCO's networks.
RESCO_EXTRA = 'pip install "forl-ma[resco]"  (sumo-rl==1.4.5)'


@dataclass(frozen=True)
class RescoScenario:
    """One RESCO scenario (RESCO's ``map_config.py`` entry).

    Args:
        folder: the scenario's folder under sumo-rl's ``nets/RESCO/``.
        route: the route file in that folder.
        start_time, end_time: RESCO's simulated interval [s].
        step_length: RESCO's decision period [s].
        yellow_length: RESCO's yellow at a phase change [s].
    """

    folder: str
    route: str
    start_time: int
    end_time: int
    step_length: int = 10
    yellow_length: int = 3

    @property
    def net(self) -> str:
        """The network file's name."""
        return f"{self.folder}.net.xml"


def _day(folder: str, start_time: int) -> RescoScenario:
    return RescoScenario(folder, f"{folder}.rou.xml", start_time, start_time + 3600)


#: scenario name → RESCO's definition (Pi-Star-Lab/RESCO, resco_benchmark/config/map_config.py).
RESCO_SCENARIOS: dict[str, RescoScenario] = {
    "resco_grid4x4": RescoScenario("grid4x4", "grid4x4_1.rou.xml", 0, 3600, 10, 3),
    "resco_arterial4x4": RescoScenario("arterial4x4", "arterial4x4_1.rou.xml", 0, 3600, 5, 2),
    "resco_cologne1": _day("cologne1", 25200),
    "resco_cologne3": _day("cologne3", 25200),
    "resco_cologne8": _day("cologne8", 25200),
    "resco_ingolstadt1": _day("ingolstadt1", 57600),
    "resco_ingolstadt7": _day("ingolstadt7", 57600),
    "resco_ingolstadt21": _day("ingolstadt21", 57600),
}


def sumo_rl_nets() -> str:
    """The ``nets`` folder of the installed sumo-rl package.

    Raises:
        ModuleNotFoundError: sumo-rl is not installed (the message names the extra).
    """
    spec = importlib.util.find_spec("sumo_rl")
    locations = list(spec.submodule_search_locations or []) if spec is not None else []
    folder = os.path.join(locations[0], "nets") if locations else ""
    if not os.path.isdir(folder):
        raise ModuleNotFoundError(
            f"the RESCO scenarios read their networks from the sumo-rl package, which is not installed: {RESCO_EXTRA}"
        )
    return folder


def resco_settings(scenario: str) -> dict[str, Any]:
    """The env settings of a RESCO scenario (:class:`~forl_ma.envs.tsc.config.TrafficConfig`
    keywords: ``net_file``, ``route_file``, ``begin_seconds``, ``episode_seconds``, ``delta_t``,
    ``yellow_time``, ``time_to_teleport``).

    Args:
        scenario: a key of :data:`RESCO_SCENARIOS` (``"resco_cologne8"``).

    Raises:
        ValueError: an unknown scenario name (the message lists the known ones).
        ModuleNotFoundError: sumo-rl is not installed.
        FileNotFoundError: the installed sumo-rl lacks the scenario's files.
    """
    try:
        sc = RESCO_SCENARIOS[scenario]
    except (KeyError, TypeError):
        raise ValueError(f"unknown scenario {scenario!r}; known: {sorted(RESCO_SCENARIOS)}") from None
    folder = os.path.join(sumo_rl_nets(), "RESCO", sc.folder)
    net_file, route_file = os.path.join(folder, sc.net), os.path.join(folder, sc.route)
    for path in (net_file, route_file):
        if not os.path.isfile(path):
            raise FileNotFoundError(f"{scenario}: {path!r} is missing from the installed sumo-rl; {RESCO_EXTRA}")
    return {
        "net_file": net_file,
        "route_file": route_file,
        "begin_seconds": sc.start_time,
        "episode_seconds": sc.end_time - sc.start_time,
        "delta_t": sc.step_length,
        "yellow_time": sc.yellow_length,
        "time_to_teleport": -1,
    }
