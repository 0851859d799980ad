"""``tsc_v0``: traffic-signal control on **any** SUMO network with traffic lights.

Agents
    One per traffic light with a green phase (agent id = SUMO tls id; ``tls_ids=`` picks a
    subset), in id order.
Action space
    ``Discrete(n_green)`` per light: the index of the green phase wanted next, the greens
    taken from the network's own program. A change shows yellow, then all-red (default: the
    network's own yellow and all-red durations); ``infos[agent]["action_mask"]`` is
    present when ``min_green > 0`` or a transition outlasts ``delta_t``, and a forbidden
    action rejects the whole step (nothing applied).
Observation space
    ``Box(0, 1, (n_green + 2 + n_approaches + n_lanes * n_cells,), float32)`` per light with
    ``observation="default"`` (:class:`forl_ma.envs.tsc.observations.DefaultObservation`);
    another registered name or an import path ``"pkg.mod:name"`` replaces it.
Reward
    ``reward="paper"``: ``scale · (waiting + braking + 0.1·co2)`` per light and decision
    (:mod:`forl_ma.envs.tsc.rewards`), or a registered / imported reward function.
Episode end
    Truncation of all agents after ``episode_seconds`` (after ``warmup_seconds``); never
    termination. ``infos[agent]["episode_metrics"]`` at the end (see
    :mod:`forl_ma.envs.tsc.parallel_env`).
Arguments
    ``net_file`` (required), ``route_file`` or ``demand``, and every other field of
    :class:`forl_ma.envs.tsc.config.TrafficConfig` as a keyword (GLOSA vehicles are attached
    from outside: ``build_env(EnvSpec(..., glosa={...}))``). ``yellow_time`` defaults to the
    network's own yellow duration here, ``all_red_time`` the network's own all-red (clearance)
    duration. ``scenario=`` names a ready scenario instead of the files: ``"resco_grid4x4"``,
    ``"resco_arterial4x4"``, ``"resco_cologne1"`` / ``3`` / ``8``, ``"resco_ingolstadt1"`` /
    ``7`` / ``21`` (the RESCO benchmark, read from the installed sumo-rl package, see
    :mod:`forl_ma.envs.tsc.resco`); other keywords override its settings.
Version history
    v0: initial release.

>>> from forl_ma.envs import tsc_v0
>>> env = tsc_v0.parallel_env(net_file="my.net.xml", route_file="my.rou.xml", seed=0)
>>> env = tsc_v0.parallel_env(scenario="resco_cologne8")
"""

from __future__ import annotations

from typing import Any

from pettingzoo import AECEnv

from forl_ma.envs.pettingzoo_api import raw_aec, wrapped_aec
from forl_ma.envs.tsc.parallel_env import TSCParallelEnv
from forl_ma.envs.tsc.resco import resco_settings

metadata = dict(TSCParallelEnv.metadata)


def parallel_env(scenario: str | None = None, **kwargs: Any) -> TSCParallelEnv:
    """The parallel env (all options as keyword arguments; picklable as a factory).

    Args:
        scenario: a named scenario (``"resco_cologne8"``, ...) whose settings the keywords
            override; None: ``net_file`` and ``route_file`` / ``demand`` are given.
        **kwargs: :class:`~forl_ma.envs.tsc.config.TrafficConfig` fields.

    Raises:
        ValueError: an unknown scenario.
        ModuleNotFoundError: a RESCO scenario without the sumo-rl package (``forl-ma[resco]``).
    """
    if scenario is not None:
        kwargs = {**resco_settings(scenario), **kwargs}
    kwargs.setdefault("yellow_time", None)
    kwargs.setdefault("all_red_time", None)
    return TSCParallelEnv(**kwargs)


def raw_env(scenario: str | None = None, **kwargs: Any) -> AECEnv:
    """The AEC env: ``parallel_to_aec(parallel_env(scenario, **kwargs))``."""
    return raw_aec(parallel_env(scenario, **kwargs))


def env(scenario: str | None = None, **kwargs: Any) -> AECEnv:
    """The AEC env with PettingZoo's standard wrappers."""
    return wrapped_aec(parallel_env(scenario, **kwargs))
