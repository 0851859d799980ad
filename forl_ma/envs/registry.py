"""Name → env-module lookup used by the CLI, trainers and benchmarks."""

from __future__ import annotations

import importlib
from typing import Any

from pettingzoo import ParallelEnv

#: Env names accepted by :func:`make_parallel_env` and the CLI, mapped to their modules.
ENV_MODULES: dict[str, str] = {
    "lunarlander_v0": "forl_ma.envs.lunarlander_v0",
    "highway_v0": "forl_ma.envs.highway_v0",
    "intersection_v0": "forl_ma.envs.intersection_v0",
    "arterial_v0": "forl_ma.envs.arterial_v0",
    "grid_v0": "forl_ma.envs.grid_v0",
    "tsc_v0": "forl_ma.envs.tsc_v0",
}


def make_parallel_env(name: str, **kwargs: Any) -> ParallelEnv:
    """Build the parallel env registered as ``name`` with keyword options ``kwargs``."""
    try:
        module_name = ENV_MODULES[name]
    except KeyError:
        known = ", ".join(sorted(ENV_MODULES))
        raise ValueError(f"unknown env {name!r}; known envs: {known}") from None
    return importlib.import_module(module_name).parallel_env(**kwargs)
