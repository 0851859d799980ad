"""Augmented action and observation spaces of a FoRL agent (paper eq. 4–7).

A FoRL agent with horizon ``L`` emits Ã_t = (A_t, Â_{t+1}, …, Â_{t+L-1}) (eq. 4). For a primitive
``Discrete(n)`` action space the augmented space is ``MultiDiscrete([n]*L)`` (eq. 5); for a flat
``Box(d)`` it is ``Box(L·d)``: L tiles of the primitive bounds (eq. 6). Element 0 (the first ``d``
entries for a Box) is executed.

The forecast-augmented observation (eq. 7) appends the L-1 forecasts emitted at t-1 for the
steps t … t+L-2 to the env's (flattened) observation: one-hot per slot for discrete actions
((L-1)·n entries), the raw values for continuous ones ((L-1)·d entries); all zeros after reset.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from gymnasium import spaces


@dataclass(frozen=True)
class PrimitiveAction:
    """What one primitive action looks like: ``n`` choices (discrete) or ``d`` dims (continuous)."""

    space: spaces.Space
    discrete: bool
    size: int  # n for Discrete(n), d for Box(d)

    @classmethod
    def of(cls, space: spaces.Space, agent: str = "?") -> "PrimitiveAction":
        if isinstance(space, spaces.Discrete):
            if int(space.start) != 0:
                raise TypeError(f"agent {agent!r}: Discrete action space must start at 0, got {space}")
            return cls(space, True, int(space.n))
        if isinstance(space, spaces.Box) and len(space.shape) == 1 and np.issubdtype(space.dtype, np.floating):
            return cls(space, False, int(space.shape[0]))
        raise TypeError(
            f"agent {agent!r}: FoRL needs a Discrete or flat float Box action space, got {space}; "
            "flatten or discretise it first"
        )


def augment_action_space(primitive: PrimitiveAction, horizon: int) -> spaces.Space:
    """Eq. 5 / 6: the action space of (A_t, Â_{t+1}, …, Â_{t+L-1})."""
    if primitive.discrete:
        return spaces.MultiDiscrete(np.full(horizon, primitive.size, dtype=np.int64), seed=None)
    box = primitive.space
    return spaces.Box(
        low=np.tile(box.low, horizon), high=np.tile(box.high, horizon), dtype=box.dtype
    )


def feedback_size(primitive: PrimitiveAction, horizon: int) -> int:
    """Number of observation entries that eq. 7 appends: (L-1)·n or (L-1)·d."""
    return (horizon - 1) * primitive.size


def augment_observation_space(obs_space: spaces.Space, primitive: PrimitiveAction, horizon: int) -> spaces.Box:
    """Eq. 7: flattened env observation ⊕ the previous step's L-1 forecasts.

    Feedback bounds are [0, 1] for one-hot slots; for continuous actions the primitive bounds,
    widened to include 0 (the value after reset).
    """
    flat = spaces.flatten_space(obs_space)
    if not isinstance(flat, spaces.Box):
        raise TypeError(f"observation space {obs_space} does not flatten to a Box")
    k = feedback_size(primitive, horizon)
    if primitive.discrete:
        fb_low, fb_high = np.zeros(k), np.ones(k)
    else:
        fb_low = np.tile(np.minimum(primitive.space.low, 0.0), horizon - 1)
        fb_high = np.tile(np.maximum(primitive.space.high, 0.0), horizon - 1)
    dtype = np.result_type(flat.dtype, np.float32)
    return spaces.Box(
        low=np.concatenate([flat.low.astype(dtype), fb_low.astype(dtype)]),
        high=np.concatenate([flat.high.astype(dtype), fb_high.astype(dtype)]),
        dtype=dtype,
    )


def encode_feedback(forecasts: np.ndarray | None, primitive: PrimitiveAction, horizon: int) -> np.ndarray:
    """Encode the L-1 forecasts of the previous step for eq. 7.

    Args:
        forecasts: ``None`` right after reset, else L-1 ints (discrete; any sequence) or (L-1, d).
    Returns:
        shape ((L-1)·n,) one-hot (discrete) or ((L-1)·d,) raw values; zeros for ``None``.
    """
    out = np.zeros(feedback_size(primitive, horizon), dtype=np.float32)
    if forecasts is None or horizon == 1:
        return out
    if primitive.discrete:
        n = primitive.size
        out[[k * n + int(f) for k, f in enumerate(forecasts)]] = 1.0
    else:
        out[:] = np.asarray(forecasts, dtype=np.float32).reshape(-1)
    return out
