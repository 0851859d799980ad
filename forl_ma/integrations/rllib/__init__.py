"""RLlib (new API stack) with the whole of FoRL: env creator, metrics, LC, masks, the libsumo
rule and probing RLlib policies. Requires ``pip install -e ".[rllib]"``; this package imports
without ray, each name below loads its submodule (and ray) on first use.

* :mod:`.env` — :func:`make_rllib_env` / :func:`register_env`: any :class:`EnvSpec` env as a
  ``gymnasium.Env`` (one agent) or RLlib ``MultiAgentEnv``; masks into Dict observations;
* :mod:`.callbacks` — :class:`FoRLMetrics`: r_env, r_pred, IF(h) from the library's infos;
* :mod:`.lc` — :class:`ForecastTargets` + :class:`FoRLPPOTorchLearner`: LC (eq. 9–10);
* :mod:`.config` — :func:`forl_ppo_config`, :func:`check_one_simulation_per_process`;
* :mod:`.policy` — :class:`RLModulePolicy`, :func:`save_checkpoint`, :func:`load_checkpoint`:
  an RLlib policy as the library's probes and evaluation see it.
"""

from __future__ import annotations

import importlib
from typing import Any

_NAMES = {
    "make_rllib_env": "env",
    "register_env": "env",
    "env_class": "env",
    "FoRLGymEnv": "env",
    "FoRLMultiAgentEnv": "env",
    "FoRLMetrics": "callbacks",
    "ForecastTargets": "lc",
    "FoRLPPOTorchLearner": "lc",
    "forl_ppo_config": "config",
    "FoRLPPOConfig": "config",
    "check_one_simulation_per_process": "config",
    "RLModulePolicy": "policy",
    "is_rllib_checkpoint": "policy",
    "load_checkpoint": "policy",
    "save_checkpoint": "policy",
}

__all__ = sorted(_NAMES)


def __getattr__(name: str) -> Any:
    module = _NAMES.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    try:
        return getattr(importlib.import_module(f"{__name__}.{module}"), name)
    except ModuleNotFoundError as e:
        if e.name and e.name.split(".")[0] == "ray":
            raise ModuleNotFoundError(
                f'{__name__}.{name} needs RLlib: pip install -e ".[rllib]" (its own environment: '
                "ray[rllib] pins gymnasium 1.2.2; `make test-ray` builds one)",
                name=e.name,
            ) from e
        raise
