"""``tsc_v0``: traffic-signal control on **any** SUMO network with traffic lights.

>>> from forl_ma.envs import tsc_v0
>>> env = tsc_v0.parallel_env(net_file="my.net.xml", route_file="my.rou.xml", seed=0)

One agent per traffic light (agent id = tls id), ``Discrete(n_green)`` actions taken from
the network's own program, lanes from its ``controlledLinks``. All keyword options of
:class:`forl_ma.envs.tsc.TSCParallelEnv` apply; ``yellow_time`` defaults to the network's
own yellow duration here.
"""

from __future__ import annotations

from typing import Any

from pettingzoo.utils.conversions import parallel_to_aec

from forl_ma.envs.tsc.parallel_env import TSCParallelEnv


class raw_env(TSCParallelEnv):  # noqa: N801 - PettingZoo naming convention
    """:class:`TSCParallelEnv` under the name ``tsc_v0``."""

    metadata = {"name": "tsc_v0", "render_modes": ["human", "rgb_array"], "is_parallelizable": True}

    def __init__(self, net_file: str, route_file: str | None = None, **kwargs: Any) -> None:
        kwargs.setdefault("yellow_time", None)
        super().__init__(net_file, route_file, **kwargs)


def parallel_env(**kwargs: Any) -> raw_env:
    """The parallel env (all options as keyword arguments; picklable as a factory)."""
    return raw_env(**kwargs)


def env(**kwargs: Any):
    """AEC version (``parallel_to_aec``) of :func:`parallel_env`."""
    return parallel_to_aec(parallel_env(**kwargs))
