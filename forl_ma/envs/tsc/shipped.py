"""Base class of the envs whose SUMO network and routes ship as package data."""

from __future__ import annotations

import os
from typing import Any

from forl_ma.envs.tsc.parallel_env import TSCParallelEnv

DATA_ROOT = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "data")


def shipped_files(name: str) -> tuple[str, str]:
    """(net file, route file) of the shipped network ``forl_ma/envs/data/<name>/<name>.*.xml``."""
    folder = os.path.join(DATA_ROOT, name)
    return os.path.join(folder, f"{name}.net.xml"), os.path.join(folder, f"{name}.rou.xml")


class ShippedNetworkEnv(TSCParallelEnv):
    """:class:`TSCParallelEnv` on the shipped network ``NETWORK``; its default routes are used
    unless ``demand=...`` asks for generated traffic. All keyword options apply."""

    NETWORK: str = ""

    def __init__(self, **kwargs: Any) -> None:
        net_file, route_file = shipped_files(self.NETWORK)
        kwargs.setdefault("net_file", net_file)
        if kwargs.get("demand") is None:
            kwargs.setdefault("route_file", route_file)
        super().__init__(**kwargs)
