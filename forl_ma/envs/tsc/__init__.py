"""Traffic-signal control on SUMO (paper appendix A.2): a decision every 3 s among green phases.

Modules, one job each:

- :mod:`.simulation` — start/step/close SUMO via libsumo or traci (one libsumo sim per process);
- :mod:`.network` — read a ``.net.xml`` and build the signals;
- :mod:`.traffic_signal` — one light: green phases, yellow/all-red, controlled lanes, SPaT timeline;
- :mod:`.measurements` — fast lane data (subscriptions per second, batched reads per decision);
- :mod:`.observations`, :mod:`.rewards` — small replaceable functions;
- :mod:`.metrics` — per-vehicle records and episode metrics (splittable by vehicle group);
- :mod:`.demand` — demand profiles → route files;
- :mod:`.controllers` — fixed-time, SUMO-actuated, max-pressure, greedy longest-queue;
- :mod:`.parallel_env` — :class:`TSCParallelEnv`, the PettingZoo ParallelEnv over any network.
"""

from forl_ma.envs.tsc.network import NetworkError
from forl_ma.envs.tsc.parallel_env import TSCParallelEnv
from forl_ma.envs.tsc.simulation import Simulation, SimulationError
from forl_ma.envs.tsc.traffic_signal import TrafficSignal

__all__ = ["NetworkError", "Simulation", "SimulationError", "TSCParallelEnv", "TrafficSignal"]
