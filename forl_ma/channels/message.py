"""The announced-forecast message (paper eq. 4: Ã_t = (A_t, Â_{t+1}, …, Â_{t+L-1})).

A :class:`Forecast` is what one agent announces at one decision: the action it executes now
followed by its forecasts for the next ``L - 1`` decision steps. It knows nothing about who
reads it or how it travels (see :mod:`forl_ma.channels.channel`).

Units: ``time`` and ``step_length`` in simulation seconds. Shapes: ``actions`` is ``(L,)``
int64 (discrete) or ``(L, d)`` float64 (continuous); ``probabilities`` is ``(L,)`` float64.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Forecast"]

# Tolerance [s] used when mapping a simulation time onto a decision step, so that a time that
# is a multiple of the step length up to float rounding (e.g. 3 * 0.1) lands on that step.
_TIME_EPS = 1e-9


def _readonly(array: np.ndarray) -> np.ndarray:
    array = np.array(array, copy=True)
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class Forecast:
    """One announcement of an agent's executed action and its forecasts (paper eq. 4).

    Args:
        sender: id of the announcing agent (e.g. the traffic light's id). Non-empty string.
        time: simulation time [s] at which the decision was made; ``actions[0]`` is in force
            from ``time`` to ``time + step_length``, ``actions[k]`` from
            ``time + k * step_length`` to ``time + (k + 1) * step_length``. Finite.
        step_length: decision step [s] (3.0 for the traffic lights). Finite, > 0.
        actions: the announced sequence, executed action first; horizon ``L = len(actions)``
            ≥ 1. Discrete: shape ``(L,)`` of non-negative integers (integral floats are
            accepted and converted to int64). Continuous: shape ``(L, d)`` of finite floats.
        probabilities: optional shape ``(L,)``; entry k is the probability the policy gave
            ``actions[k]`` (for a discrete policy the softmax mass of the announced class).
            Each in [0, 1].

    The arrays are stored as read-only copies, so a message cannot change after it is
    published. Bad input raises ``ValueError`` (or ``TypeError`` for a wrong type) naming
    the field.
    """

    sender: str
    time: float
    step_length: float
    actions: np.ndarray
    probabilities: np.ndarray | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.sender, str) or not self.sender:
            raise ValueError(f"Forecast.sender must be a non-empty string, got {self.sender!r}")
        try:
            time = float(self.time)
            step = float(self.step_length)
        except (TypeError, ValueError) as exc:
            raise TypeError(
                f"Forecast.time and Forecast.step_length must be numbers, got {self.time!r} and {self.step_length!r}"
            ) from exc
        if not math.isfinite(time):
            raise ValueError(f"Forecast.time must be finite, got {self.time!r}")
        if not math.isfinite(step) or step <= 0.0:
            raise ValueError(f"Forecast.step_length must be finite and > 0 s, got {self.step_length!r}")
        object.__setattr__(self, "time", time)
        object.__setattr__(self, "step_length", step)
        object.__setattr__(self, "actions", _readonly(self._check_actions(self.actions)))
        if self.probabilities is not None:
            object.__setattr__(self, "probabilities", _readonly(self._check_probabilities(self.probabilities)))

    @staticmethod
    def _check_actions(actions) -> np.ndarray:
        try:
            arr = np.asarray(actions)
        except Exception as exc:  # ragged lists and the like
            raise ValueError(f"Forecast.actions is not an array: {exc}") from exc
        if arr.dtype == object or arr.dtype.kind not in "iuf":
            raise ValueError(
                f"Forecast.actions must be integers (discrete) or floats (continuous), got dtype {arr.dtype}"
            )
        if arr.ndim not in (1, 2):
            raise ValueError(
                f"Forecast.actions must have shape (L,) (discrete) or (L, d) (continuous), got {arr.shape}"
            )
        if arr.shape[0] == 0:
            raise ValueError("Forecast.actions is empty: a forecast announces at least the executed action")
        if arr.ndim == 2:
            if arr.shape[1] == 0:
                raise ValueError(f"Forecast.actions has shape {arr.shape}: continuous actions need d >= 1")
            arr = arr.astype(np.float64)
            if not np.all(np.isfinite(arr)):
                raise ValueError("Forecast.actions contains NaN or infinite values")
            return arr
        if arr.dtype.kind == "f":
            if not np.all(np.isfinite(arr)):
                raise ValueError("Forecast.actions contains NaN or infinite values")
            if not np.all(arr == np.round(arr)):
                raise ValueError(
                    "Forecast.actions of shape (L,) are discrete and must be integers; "
                    "continuous actions need shape (L, d)"
                )
        arr = arr.astype(np.int64)
        if np.any(arr < 0):
            raise ValueError(f"Forecast.actions: discrete actions must be >= 0, got {arr.tolist()}")
        return arr

    def _check_probabilities(self, probabilities) -> np.ndarray:
        try:
            arr = np.asarray(probabilities, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"Forecast.probabilities is not a float array: {exc}") from exc
        if arr.shape != (self.actions.shape[0],):
            raise ValueError(
                f"Forecast.probabilities must have shape ({self.actions.shape[0]},) to match actions, got {arr.shape}"
            )
        if np.any(np.isnan(arr)):
            raise ValueError("Forecast.probabilities contains NaN")
        if np.any((arr < 0.0) | (arr > 1.0)):
            raise ValueError(f"Forecast.probabilities must lie in [0, 1], got {arr.tolist()}")
        return arr

    # ------------------------------------------------------------------ views
    @property
    def horizon(self) -> int:
        """Number of announced steps L (executed action included)."""
        return int(self.actions.shape[0])

    @property
    def discrete(self) -> bool:
        """True for discrete actions (shape ``(L,)``), False for continuous ``(L, d)``."""
        return self.actions.ndim == 1

    @property
    def end_time(self) -> float:
        """Simulation time [s] at which the announced sequence ends: ``time + L * step_length``."""
        return self.time + self.horizon * self.step_length

    def step_index(self, t: float) -> int | None:
        """Index k of the announced step in force at simulation time ``t`` [s], or None.

        Step k covers ``[time + k * step_length, time + (k + 1) * step_length)``. Returns None
        before ``time`` and from ``end_time`` on (nothing was announced there).
        """
        k = math.floor((float(t) - self.time) / self.step_length + _TIME_EPS)
        if k < 0 or k >= self.horizon:
            return None
        return k

    def covers(self, t: float) -> bool:
        """True if an announced action is in force at simulation time ``t`` [s]."""
        return self.step_index(t) is not None

    def action_at(self, t: float):
        """The announced action in force at simulation time ``t`` [s], or None outside
        ``[time, end_time)``. An ``int`` for discrete actions, a read-only ``(d,)`` array for
        continuous ones."""
        k = self.step_index(t)
        if k is None:
            return None
        return int(self.actions[k]) if self.discrete else self.actions[k]

    def truncated(self, steps: int) -> Forecast:
        """This forecast keeping only its first ``steps`` announced steps (1 ≤ steps).

        Returns ``self`` when nothing would be removed."""
        steps = int(steps)
        if steps < 1:
            raise ValueError(f"truncated(steps) needs steps >= 1, got {steps}")
        if steps >= self.horizon:
            return self
        probs = None if self.probabilities is None else self.probabilities[:steps]
        return Forecast(self.sender, self.time, self.step_length, self.actions[:steps], probs)

    # ------------------------------------------------------------ equality
    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Forecast):
            return NotImplemented
        if (self.sender, self.time, self.step_length) != (other.sender, other.time, other.step_length):
            return False
        if self.actions.shape != other.actions.shape or not np.array_equal(self.actions, other.actions):
            return False
        if (self.probabilities is None) != (other.probabilities is None):
            return False
        if self.probabilities is None or other.probabilities is None:
            return True
        return bool(np.array_equal(self.probabilities, other.probabilities))

    def __hash__(self) -> int:
        return hash((self.sender, self.time, self.step_length, self.actions.tobytes()))
