"""PettingZoo's module convention for our parallel envs, in one place.

Every ``forl_ma.envs.<name>_v0`` module exposes, as PettingZoo defines them for an env written
in the parallel API:

- ``parallel_env(**kwargs)`` — the :class:`pettingzoo.ParallelEnv`;
- ``raw_env(**kwargs)`` — the AEC env, ``parallel_to_aec(parallel_env(**kwargs))``;
- ``env(**kwargs)`` — that AEC env with PettingZoo's standard wrappers
  (:func:`wrapped_aec`: out-of-bounds actions asserted, call order enforced);
- ``metadata`` — ``name``, ``render_modes``, ``is_parallelizable``.
"""

from __future__ import annotations

from pettingzoo import AECEnv, ParallelEnv
from pettingzoo.utils import parallel_to_aec, wrappers

__all__ = ["raw_aec", "wrapped_aec"]


def raw_aec(parallel: ParallelEnv) -> AECEnv:
    """The AEC version of ``parallel`` (PettingZoo's ``raw_env`` of a parallel env)."""
    return parallel_to_aec(parallel)


def wrapped_aec(parallel: ParallelEnv) -> AECEnv:
    """PettingZoo's ``env()``: :func:`raw_aec` wrapped in ``AssertOutOfBoundsWrapper`` (an
    action outside its agent's space fails at once) and ``OrderEnforcingWrapper`` (``step``
    before ``reset`` and similar misuse raise)."""
    aec = wrappers.AssertOutOfBoundsWrapper(raw_aec(parallel))
    return wrappers.OrderEnforcingWrapper(aec)
