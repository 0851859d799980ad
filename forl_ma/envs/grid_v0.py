"""``grid_v0``: a 2x2 grid of coupled four-arm intersections ``A0, A1, B0, B1`` 300 m apart (same junction layout as intersection_v0).

Shipped network and default routes in ``forl_ma/envs/data/grid/`` (made by
``scripts/generate_networks.py``; default demand: the ``"paper"`` profile, 100-750 veh/h per
approach over 3600 s). Pass ``demand=...`` for another profile (see
:mod:`forl_ma.envs.tsc.demand`). Decisions every 3 s among the 4 green phases, 3 s yellow.
All keyword options of :class:`forl_ma.envs.tsc.TSCParallelEnv` apply.

>>> from forl_ma.envs import grid_v0
>>> env = grid_v0.parallel_env(seed=0, episode_seconds=3600)
"""

from __future__ import annotations

from typing import Any

from pettingzoo.utils.conversions import parallel_to_aec

from forl_ma.envs.tsc.shipped import ShippedNetworkEnv, shipped_files

NET_FILE, ROUTE_FILE = shipped_files("grid")


class raw_env(ShippedNetworkEnv):  # noqa: N801 - PettingZoo naming convention
    """grid_v0 as a PettingZoo ParallelEnv (see module docstring)."""

    metadata = {"name": "grid_v0", "render_modes": ["human", "rgb_array"], "is_parallelizable": True}
    NETWORK = "grid"


def parallel_env(**kwargs: Any) -> raw_env:
    """The parallel env (all options as keyword arguments; picklable as a factory)."""
    return raw_env(**kwargs)


def env(**kwargs: Any):
    """AEC version (``parallel_to_aec``) of :func:`parallel_env`."""
    return parallel_to_aec(parallel_env(**kwargs))
