"""``arterial_v0``: a corridor of 3 coupled four-arm intersections ``A0 - B0 - C0`` 300 m apart (same junction layout as intersection_v0); vehicles leaving one light reach the next.

Shipped network and default routes in ``forl_ma/envs/data/arterial/`` (made by
``scripts/generate_networks.py``; default demand: the ``"paper"`` profile, 100-750 veh/h per
approach over 3600 s). Pass ``demand=...`` for another profile (see
:mod:`forl_ma.envs.tsc.demand`). Decisions every 3 s among the 4 green phases, 3 s yellow.
All keyword options of :class:`forl_ma.envs.tsc.TSCParallelEnv` apply.

>>> from forl_ma.envs import arterial_v0
>>> env = arterial_v0.parallel_env(seed=0, episode_seconds=3600)
"""

from __future__ import annotations

import os
from typing import Any

from pettingzoo.utils.conversions import parallel_to_aec

from forl_ma.envs.tsc.parallel_env import TSCParallelEnv

DATA_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data", "arterial")
NET_FILE = os.path.join(DATA_DIR, "arterial.net.xml")
ROUTE_FILE = os.path.join(DATA_DIR, "arterial.rou.xml")


class raw_env(TSCParallelEnv):  # noqa: N801 - PettingZoo naming convention
    """arterial_v0 as a PettingZoo ParallelEnv (see module docstring)."""

    metadata = {"name": "arterial_v0", "render_modes": ["human"], "is_parallelizable": True}

    def __init__(self, **kwargs: Any) -> None:
        kwargs.setdefault("net_file", NET_FILE)
        if "demand" not in kwargs or kwargs["demand"] is None:
            kwargs.setdefault("route_file", ROUTE_FILE)
        super().__init__(**kwargs)


def parallel_env(**kwargs: Any) -> raw_env:
    """The parallel env (all options as keyword arguments; picklable as a factory)."""
    return raw_env(**kwargs)


def env(**kwargs: Any):
    """AEC version (``parallel_to_aec``) of :func:`parallel_env`."""
    return parallel_to_aec(parallel_env(**kwargs))
