"""``intersection_v0``: the paper's single four-arm intersection (appendix A.2): one light ``A0``, 3 incoming lanes per arm (right+through, through, left), 4 green phases (N-S through, N-S left, E-W through, E-W left), 100 m observed per lane.

Shipped network and default routes in ``forl_ma/envs/data/intersection/`` (made by
``scripts/generate_networks.py``; default demand: the ``"paper"`` profile, 100-750 veh/h per
approach over 3600 s). Pass ``demand=...`` for another profile (see
:mod:`forl_ma.envs.tsc.demand`). Decisions every 3 s among the 4 green phases, 3 s yellow.
All keyword options of :class:`forl_ma.envs.tsc.TSCParallelEnv` apply.

Agent ``"A0"``; ``Discrete(4)`` (0 N-S through, 1 N-S left, 2 E-W through, 3 E-W left); a change
shows 3 s yellow first (``all_red_time`` adds all-red). Observation ``Box(0, 1, (130,), float32)``:
green one-hot (4), in-transition flag, time in green / 60 s, volume per approach (4), 10 m cell
occupancy of the 12 incoming lanes up to 100 m (120). Reward per 3 s decision
``-(waiting veh·s) - (braking beyond 2.5 m/s²) - 0.1·(CO2 g)`` (:mod:`forl_ma.envs.tsc.rewards`).
Episodes truncate at 3600 s with ``infos["A0"]["episode_metrics"]`` (mean waiting time per
vehicle [s], total CO2 [kg], stops per vehicle, throughput, teleports).

>>> from forl_ma.envs import intersection_v0
>>> env = intersection_v0.parallel_env(seed=0, episode_seconds=3600)
"""

from __future__ import annotations

from typing import Any

from pettingzoo.utils.conversions import parallel_to_aec

from forl_ma.envs.tsc.shipped import ShippedNetworkEnv, shipped_files

NET_FILE, ROUTE_FILE = shipped_files("intersection")


class raw_env(ShippedNetworkEnv):  # noqa: N801 - PettingZoo naming convention
    """intersection_v0 as a PettingZoo ParallelEnv (see module docstring)."""

    metadata = {"name": "intersection_v0", "render_modes": ["human", "rgb_array"], "is_parallelizable": True}
    NETWORK = "intersection"


def parallel_env(**kwargs: Any) -> raw_env:
    """The parallel env (all options as keyword arguments; picklable as a factory)."""
    return raw_env(**kwargs)


def env(**kwargs: Any):
    """AEC version (``parallel_to_aec``) of :func:`parallel_env`."""
    return parallel_to_aec(parallel_env(**kwargs))
