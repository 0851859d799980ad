"""Observation and reward functions by name: the small registry a run config refers to.

``TrafficConfig.observation`` / ``.reward`` (the env's ``observation=`` / ``reward=``) is one of

- a registered name: ``"default"`` (:class:`~.observations.DefaultObservation`, the paper's
  observation) / ``"paper"`` (:class:`~.rewards.PaperReward`); add more with
  :func:`register_observation` / :func:`register_reward`;
- an import path ``"pkg.module:name"`` naming an object that satisfies the protocol
  (:class:`~.observations.ObservationFunction` / :class:`~.rewards.RewardFunction`);
- such an object itself.

Registered names map to factories ``factory(config) -> function``, so a registered function
can read the config (e.g. the observation range, the reward weights).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any

from forl_ma.envs.tsc.config import TrafficConfig
from forl_ma.envs.tsc.observations import DefaultObservation, ObservationFunction
from forl_ma.envs.tsc.rewards import PaperReward, RewardFunction

__all__ = [
    "OBSERVATIONS",
    "REWARDS",
    "register_observation",
    "register_reward",
    "resolve_observation",
    "resolve_reward",
]

#: name → factory(config) of the observation functions a config may name.
OBSERVATIONS: dict[str, Callable[[TrafficConfig], ObservationFunction]] = {
    "default": lambda cfg: DefaultObservation(cfg.obs_distance_m, cfg.cell_length_m),
}
#: name → factory(config) of the reward functions a config may name.
REWARDS: dict[str, Callable[[TrafficConfig], RewardFunction]] = {
    "paper": lambda cfg: PaperReward(cfg.reward_weights, cfg.reward_scale),
}


def register_observation(name: str, factory: Callable[[TrafficConfig], ObservationFunction]) -> None:
    """Make ``observation=name`` build ``factory(config)``."""
    OBSERVATIONS[_check_name(name, OBSERVATIONS)] = factory


def register_reward(name: str, factory: Callable[[TrafficConfig], RewardFunction]) -> None:
    """Make ``reward=name`` build ``factory(config)``."""
    REWARDS[_check_name(name, REWARDS)] = factory


def resolve_observation(spec: Any, config: TrafficConfig) -> ObservationFunction:
    """The observation function ``spec`` names (see module docstring).

    Raises:
        ValueError: unknown name or import path.
        TypeError: the object lacks ``space`` / ``__call__``.
    """
    fn = _resolve(spec, config, OBSERVATIONS, "observation")
    if not isinstance(fn, ObservationFunction):
        raise TypeError(
            f"observation {spec!r} must have space(signal) and __call__(signal, measurement); got {type(fn).__name__}"
        )
    return fn


def resolve_reward(spec: Any, config: TrafficConfig) -> RewardFunction:
    """The reward function ``spec`` names (see module docstring).

    Raises:
        ValueError: unknown name or import path.
        TypeError: the object is not callable.
    """
    fn = _resolve(spec, config, REWARDS, "reward")
    if not callable(fn):
        raise TypeError(f"reward {spec!r} must be callable as fn(terms, measurement) -> float; got {type(fn).__name__}")
    return fn


def _resolve(spec: Any, config: TrafficConfig, registry: dict, kind: str) -> Any:
    if not isinstance(spec, str):
        return spec
    if ":" in spec:
        module_name, _, attr = spec.partition(":")
        try:
            obj = importlib.import_module(module_name)
            for part in attr.split("."):
                obj = getattr(obj, part)
        except (ImportError, AttributeError) as exc:
            raise ValueError(f"{kind} {spec!r}: cannot import it ({exc})") from exc
        return obj
    try:
        return registry[spec](config)
    except KeyError:
        raise ValueError(
            f"unknown {kind} {spec!r}; registered: {sorted(registry)} (or an import path 'pkg.module:name')"
        ) from None


def _check_name(name: str, registry: dict) -> str:
    if not isinstance(name, str) or not name or ":" in name:
        raise ValueError(f"a registered name must be a non-empty string without ':', got {name!r}")
    return name
