"""``grid_v0``: a 2x2 grid of coupled four-arm intersections ``A0, A1, B0, B1``.

The lights are 300 m apart (same junction layout as ``intersection_v0``); shipped in
``forl_ma/envs/data/grid/``.

Agents
    ``["A0", "A1", "B0", "B1"]``.
Action space
    ``Discrete(4)`` per light: the green phase wanted next (0 N-S through, 1 N-S left, 2 E-W
    through, 3 E-W left). A change shows 3 s yellow first (``all_red_time`` adds all-red);
    with ``min_green > 0`` or a transition longer than ``delta_t``, ``infos[agent]
    ["action_mask"]`` says which greens are allowed and a forbidden one is rejected (the whole
    step, nothing applied).
Observation space
    ``Box(0, 1, (130,), float32)`` per light: green one-hot (4), in-transition flag, time in
    green / 60 s, volume per approach (4), 10 m cell occupancy of the 12 incoming lanes up to
    100 m (120) (``observation="default"``).
Reward
    Per light and 3 s decision ``-(waiting veh·s) - (braking beyond 2.5 m/s²) - 0.1·(CO2 g)``
    on its incoming lanes (``reward="paper"``, :mod:`forl_ma.envs.tsc.rewards`).
Episode end
    Truncation of all agents at ``episode_seconds`` (default 3600 s), never termination;
    ``infos[agent]["episode_metrics"]`` then holds the network's mean waiting time per vehicle
    [s], total CO2 [kg], stops per vehicle, throughput and teleports.
Arguments
    Every field of :class:`forl_ma.envs.tsc.config.TrafficConfig` as a keyword (``seed``,
    ``episode_seconds``, ``delta_t``, ``yellow_time``, ``min_green``, ``demand``, ``co2``,
    ``observation``, ``reward``, ...). GLOSA vehicles are attached from outside:
    ``build_env(EnvSpec(..., glosa={...}))`` (:mod:`forl_ma.envs.spec`, :mod:`forl_ma.glosa`).
    Default routes: the shipped ``"paper"`` demand profile (100-750 veh/h per approach over
    3600 s, made by ``scripts/generate_networks.py``); ``demand=...`` generates other traffic
    (:mod:`forl_ma.envs.tsc.demand`).
Version history
    v0: initial release (the paper's appendix A.2 setting).

>>> from forl_ma.envs import grid_v0
>>> env = grid_v0.parallel_env(seed=0, episode_seconds=3600)
"""

from __future__ import annotations

from forl_ma.envs.tsc.shipped import ShippedScenario

SCENARIO = ShippedScenario(name="grid_v0", network="grid")
NET_FILE, ROUTE_FILE = SCENARIO.files
metadata = SCENARIO.metadata
parallel_env = SCENARIO.parallel_env
raw_env = SCENARIO.raw_env
env = SCENARIO.env
