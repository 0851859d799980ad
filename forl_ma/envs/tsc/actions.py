"""Checking a step's whole action dict before any of it is applied: :func:`validate_actions`.

A multi-agent step is all or nothing: every key, every value and every light's mask is checked
first, so a rejected step leaves every light as it was and a corrected retry works.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from forl_ma.envs.tsc.traffic_signal import TrafficSignal

__all__ = ["as_action_index", "validate_actions"]


def as_action_index(agent: str, action: Any) -> int:
    """The integer green index an action value denotes.

    Accepts Python/numpy integers, 0-d integer arrays and integral finite floats.

    Raises:
        ValueError: not a scalar, not finite, or not a whole number.
    """
    if type(action) is int or isinstance(action, np.integer):  # fast path
        return int(action)
    if isinstance(action, bool):
        raise ValueError(f"action for agent {agent!r} must be an integer, got {action!r}")
    arr = np.asarray(action)
    if arr.shape != ():
        raise ValueError(f"action for agent {agent!r} must be a scalar integer, got {action!r}")
    if np.issubdtype(arr.dtype, np.integer):
        return int(arr)
    if np.issubdtype(arr.dtype, np.floating):
        value = float(arr)
        if not math.isfinite(value):
            raise ValueError(f"action for agent {agent!r} must be finite, got {action!r}")
        if value == int(value):
            return int(value)
    raise ValueError(f"action for agent {agent!r} must be an integer, got {action!r}")


def validate_actions(
    actions: Mapping[str, Any], agents: Sequence[str], signals: Mapping[str, TrafficSignal], now: float
) -> dict[str, int]:
    """Check a whole action dict; returns ``{agent: green index}`` or raises, applying nothing.

    Args:
        actions: ``{agent: action}`` for one step.
        agents: the live agents (each must act).
        signals: agent id → its light.
        now: simulated time of the decision [s] (for the masks).

    Raises:
        TypeError: ``actions`` is not a mapping.
        ValueError: an unknown or missing agent, a value that is not a finite integer, one
            outside the agent's action space, or one its ``action_mask`` forbids; the message
            names the agent.
    """
    if not isinstance(actions, Mapping):
        raise TypeError(f"actions must be a dict {{agent: action}}, got {type(actions).__name__}")
    unknown = [a for a in actions if a not in signals]
    if unknown:
        raise ValueError(f"actions for unknown agents {unknown}; agents are {list(agents)}")
    missing = [a for a in agents if a not in actions]
    if missing:
        raise ValueError(f"no action for agents {missing}: every live agent must act each step")
    out = {}
    for agent, act in actions.items():
        a = as_action_index(agent, act)
        signals[agent].check_action(a, now)
        out[agent] = a
    return out
