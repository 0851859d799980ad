"""Test helpers for users and for this package's own tests (as ``pettingzoo.test`` is).

- :func:`check_env`: PettingZoo's API and seed tests on a user's env, raw and FoRL-wrapped,
  plus the FoRL invariants (:mod:`forl_ma.testing.check`); ``forl-ma check ENV_SPEC``.
- :mod:`forl_ma.testing.toy_envs`: tiny deterministic envs (:class:`ToyEnv`, :class:`ClockEnv`,
  :class:`ConstantEnv`).
- :mod:`forl_ma.testing.scripted_policies`: probe policies of known forecastability (imported
  on their own: they need :mod:`forl_ma.probes`).
"""

from forl_ma.testing.check import CheckResult, check_env
from forl_ma.testing.toy_envs import ClockEnv, ConstantEnv, ToyEnv

__all__ = ["CheckResult", "ClockEnv", "ConstantEnv", "ToyEnv", "check_env"]
