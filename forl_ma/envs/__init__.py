"""PettingZoo parallel environments.

Modules in PettingZoo's convention (:mod:`forl_ma.envs.pettingzoo_api`): each exposes
``parallel_env(**kwargs)`` (the ParallelEnv), ``raw_env(**kwargs)`` (the AEC env),
``env(**kwargs)`` (the AEC env with PettingZoo's standard wrappers) and ``metadata``; its
docstring is the env's manual:

- ``lunarlander_v0``: Gymnasium LunarLander-v3 as a one-agent parallel env (discrete).
- ``highway_v0``: highway-env's highway-fast-v0 as a one-agent parallel env
  (``continuous=True`` for ContinuousAction, ``False`` for DiscreteMetaAction).

- ``intersection_v0``: the paper's SUMO four-arm intersection (appendix A.2), one light.
- ``arterial_v0``: a corridor of 3 coupled signals; ``grid_v0``: a 2×2 grid of signals.
- ``tsc_v0``: any SUMO network with traffic lights (``net_file=..., route_file=...``).

Import them as ``from forl_ma.envs import lunarlander_v0``; submodules load lazily so that
importing one env never imports another env's simulator.
"""

from forl_ma.envs.registry import ENV_MODULES, make_parallel_env

__all__ = ["ENV_MODULES", "make_parallel_env"]
