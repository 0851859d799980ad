"""Traffic-signal control on SUMO (paper appendix A.2).

Modules, one job each:

- :mod:`.simulation` — start/step/close SUMO via libsumo or traci (one libsumo sim per process);
- :mod:`.network` — read a ``.net.xml`` and build the signals;
- :mod:`.signal_rules` — SUMO state characters and the phase-change rule (yellow, all-red, replay);
- :mod:`.traffic_signal` — one light: green phases, masks, controlled lanes;
- :mod:`.measurements` — fast lane data (subscriptions per second, batched reads per decision);
- :mod:`.observations`, :mod:`.rewards` — small replaceable functions;
- :mod:`.metrics` — per-vehicle records and episode metrics (splittable by vehicle group);
- :mod:`.demand` — demand profiles → route files;
- :mod:`.controllers` — fixed-time, SUMO-actuated, max-pressure, greedy longest-queue;
- :mod:`.config` — :class:`TrafficConfig`, every setting, frozen and validated;
- :mod:`.scenario_files`, :mod:`.sumo_command` — generated SUMO XML and the SUMO command line;
- :mod:`.actions` — the whole action dict validated before any of it is applied;
- :mod:`.components` — observation / reward functions by name (``"default"``, ``"paper"``);
- :mod:`.parallel_env` — :class:`TSCParallelEnv`, the PettingZoo ParallelEnv over any network;
- :mod:`.shipped` — the shipped networks' scenario factory (``intersection_v0`` ...).
"""

from forl_ma.envs.tsc.config import TrafficConfig
from forl_ma.envs.tsc.network import NetworkError
from forl_ma.envs.tsc.parallel_env import TSCParallelEnv
from forl_ma.envs.tsc.simulation import Simulation, SimulationError
from forl_ma.envs.tsc.traffic_signal import TrafficSignal

__all__ = ["NetworkError", "Simulation", "SimulationError", "TSCParallelEnv", "TrafficConfig", "TrafficSignal"]
