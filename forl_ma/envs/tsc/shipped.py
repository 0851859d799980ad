"""The envs whose SUMO network and routes ship as package data: one scenario factory.

``intersection_v0``, ``arterial_v0`` and ``grid_v0`` differ only in their manual (the module
docstring) and their data (``forl_ma/envs/data/<network>/``). Each module holds a
:class:`ShippedScenario` and exposes its ``parallel_env`` / ``raw_env`` / ``env`` /
``metadata`` (PettingZoo's convention, :mod:`forl_ma.envs.pettingzoo_api`).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

from pettingzoo import AECEnv

from forl_ma.envs.pettingzoo_api import raw_aec, wrapped_aec
from forl_ma.envs.tsc.parallel_env import TSCParallelEnv

__all__ = ["DATA_ROOT", "ShippedScenario", "shipped_files"]

DATA_ROOT = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "data")


def shipped_files(network: str) -> tuple[str, str]:
    """(net file, route file) of the shipped network ``forl_ma/envs/data/<network>/<network>.*.xml``."""
    folder = os.path.join(DATA_ROOT, network)
    return os.path.join(folder, f"{network}.net.xml"), os.path.join(folder, f"{network}.rou.xml")


@dataclass(frozen=True)
class ShippedScenario:
    """A shipped network under a PettingZoo env name.

    Args:
        name: the env name (``"grid_v0"``), the ``metadata["name"]`` of its envs.
        network: the folder under ``forl_ma/envs/data`` holding ``<network>.net.xml`` and the
            default routes ``<network>.rou.xml``.
    """

    name: str
    network: str

    @property
    def files(self) -> tuple[str, str]:
        """(net file, default route file)."""
        return shipped_files(self.network)

    @property
    def metadata(self) -> dict[str, Any]:
        """PettingZoo metadata of the env (``name``, ``render_modes``, ``is_parallelizable``)."""
        return {**TSCParallelEnv.metadata, "name": self.name}

    def parallel_env(self, **kwargs: Any) -> TSCParallelEnv:
        """The :class:`TSCParallelEnv` on this network (every keyword of
        :class:`~forl_ma.envs.tsc.config.TrafficConfig` applies; the default routes are used
        unless ``route_file=`` or ``demand=`` is given)."""
        net_file, route_file = self.files
        kwargs.setdefault("net_file", net_file)
        if kwargs.get("demand") is None:
            kwargs.setdefault("route_file", route_file)
        env = TSCParallelEnv(**kwargs)
        env.metadata = self.metadata
        return env

    def raw_env(self, **kwargs: Any) -> AECEnv:
        """The AEC env: ``parallel_to_aec(parallel_env(**kwargs))``."""
        return raw_aec(self.parallel_env(**kwargs))

    def env(self, **kwargs: Any) -> AECEnv:
        """The AEC env with PettingZoo's standard wrappers."""
        return wrapped_aec(self.parallel_env(**kwargs))
