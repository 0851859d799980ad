"""Per-agent bookkeeping of announced forecasts: the RC reward (eq. 8) and Internal Forecast windows.

At each step t the agent announces ``Ã_t = (A_t, Â^{(1)}_t, …, Â^{(L-1)}_t)`` where ``Â^{(k)}_t`` is
its k-step forecast for step t+k. The ledger remembers the last L-1 announcements of the current
episode and, when A_t is executed, compares it with every earlier forecast made for step t.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from typing import Any

import numpy as np

from forl_ma.forl.layout import rc_weights
from forl_ma.forl.outcomes import IFWindow, mismatch
from forl_ma.forl.spec import ForecastSpec

__all__ = ["rc_reward", "ForecastLedger"]


def rc_reward(mismatches: Sequence[float], weights: Sequence[float]) -> float:
    """Eq. 8: r_pred_t = −Σ_{k=1}^{L−1} κ β^{k−1} · mismatch(Â^{(k)}_{t−k}, A_t).

    Args:
        mismatches: ``mismatches[k-1]`` is the mismatch of the k-step forecast made at t−k
            (:func:`~forl_ma.forl.outcomes.mismatch`); only forecasts that exist are listed
            (fewer than L−1 in an episode's first steps).
        weights: κ β^{k−1} for k = 1..L−1 (:func:`~forl_ma.forl.layout.rc_weights`).
    Returns:
        r_pred_t ≤ 0 [reward units].
    """
    total = 0.0
    for w, m in zip(weights, mismatches):
        total += w * m
    return -total


class ForecastLedger:
    """RC reward and IF(h) bookkeeping for one agent over one episode.

    :meth:`record` takes step t's augmented action and returns ``(r_pred, resolved)`` where
    ``resolved`` maps each horizon h ∈ 2..L whose window [t−h+1, t] just closed inside this
    episode to that window's outcome (:class:`~forl_ma.forl.outcomes.IFWindow`): a bool "the
    announced (A_s, Â_{s+1}, …, Â_{s+h−1}) equals the executed (A_s, …, A_{s+h−1})" for discrete
    actions, or the accumulated error Σ_{k=1}^{h−1} ‖Â^{(k)}_s − A_{s+k}‖₂ for continuous ones
    (s = t−h+1). h = 1 is trivially exact and omitted.

    Args:
        spec: horizon L, κ and β (eq. 8).
        discrete: whether the primitive action is discrete.
    """

    def __init__(self, spec: ForecastSpec, discrete: bool):
        if not isinstance(spec, ForecastSpec):
            raise TypeError(f"spec must be a ForecastSpec, got {type(spec).__name__}")
        self.spec = spec
        self.horizon = spec.horizon
        self.discrete = bool(discrete)
        self._window = IFWindow(self.discrete)
        self._weights = rc_weights(spec.horizon, spec.kappa, spec.beta).tolist()
        # [forecasts of step s for s+1..s+L-1, running window outcome]; newest first
        self._past: deque[list] = deque(maxlen=max(spec.horizon - 1, 0))

    def reset(self) -> None:
        self._past.clear()

    def record(self, executed, forecasts) -> tuple[float, dict[int, bool | float]]:
        """Register step t: ``executed`` = A_t, ``forecasts`` = (Â^{(1)}_t, …, Â^{(L-1)}_t).

        Discrete actions may come as ints / int sequences (fastest) or numpy arrays;
        continuous ones as arrays of shape (d,) and (L-1, d).

        Returns:
            (r_pred_t of eq. 8, {h: outcome of the IF(h) window that closed at t}).
        """
        resolved: dict[int, bool | float] = {}
        mismatches = []
        discrete = self.discrete
        extend = self._window.extend
        if discrete:
            executed = int(executed)
        for k, entry in enumerate(self._past, start=1):  # entry made at t-k
            m = mismatch(entry[0][k - 1], executed, discrete)
            mismatches.append(m)
            entry[1] = extend(entry[1], m)
            resolved[k + 1] = entry[1]
        if self.horizon > 1:
            if discrete:  # the layout's split gives a list of ints already
                past: Any = forecasts if type(forecasts) is list else [int(f) for f in forecasts]
            else:
                past = np.asarray(forecasts)
            self._past.appendleft([past, self._window.start()])
        return rc_reward(mismatches, self._weights), resolved
