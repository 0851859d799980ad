"""Per-agent bookkeeping of announced forecasts: the RC reward (eq. 8) and Internal Forecast hits.

At each step t the agent announces ``Ã_t = (A_t, Â^{(1)}_t, …, Â^{(L-1)}_t)`` where ``Â^{(k)}_t`` is
its k-step forecast for step t+k. The ledger remembers the last L-1 announcements of the current
episode and, when A_t is executed, compares it with every earlier forecast made for step t.
"""

from __future__ import annotations

from collections import deque

import numpy as np


def mismatch(forecast: np.ndarray | int, action: np.ndarray | int, discrete: bool) -> float:
    """Eq. 8's per-forecast term: 1{Â ≠ A} (discrete) or ‖Â − A‖₂ (continuous)."""
    if discrete:
        return 0.0 if forecast == action else 1.0
    return float(np.linalg.norm(np.asarray(forecast, dtype=np.float64) - np.asarray(action, dtype=np.float64)))


def rc_reward(mismatches: list[float], kappa: float, beta: float) -> float:
    """Eq. 8: r_pred_t = −Σ_{k=1}^{L−1} κ β^{k−1} · mismatch(Â^{(k)}_{t−k}, A_t).

    Args:
        mismatches: ``mismatches[k-1]`` is the mismatch of the k-step forecast made at t−k;
            only forecasts that exist are listed (fewer than L−1 in an episode's first steps).
    """
    return -float(sum(kappa * beta ** (k - 1) * m for k, m in enumerate(mismatches, start=1)))


class ForecastLedger:
    """RC reward and IF(h) bookkeeping for one agent over one episode.

    :meth:`record` takes step t's augmented action and returns
    ``(r_pred, resolved)`` where ``resolved`` maps each horizon h ∈ 2..L whose window
    [t−h+1, t] just closed inside this episode to the outcome for the step s = t−h+1:
    a bool "the announced (A_s, Â_{s+1}, …, Â_{s+h−1}) equals the executed (A_s, …, A_{s+h−1})"
    for discrete actions, or the accumulated error Σ_{k=1}^{h−1} ‖Â^{(k)}_s − A_{s+k}‖₂ for
    continuous ones. IF(h) is the mean over resolved steps; h = 1 is trivially exact and omitted.
    """

    def __init__(self, horizon: int, kappa: float, beta: float, discrete: bool):
        self.horizon = horizon
        self.kappa = kappa
        self.beta = beta
        self.discrete = discrete
        # eq. 8's weights κ β^{k-1} for k = 1..L-1, computed once
        self._weights = [kappa * beta ** (k - 1) for k in range(1, horizon)]
        # [forecasts of step s for s+1..s+L-1, running match flag or running error]; newest first
        self._past: deque[list] = deque(maxlen=max(horizon - 1, 0))

    def reset(self) -> None:
        self._past.clear()

    def record(self, executed, forecasts) -> tuple[float, dict[int, bool | float]]:
        """Register step t: ``executed`` = A_t, ``forecasts`` = (Â^{(1)}_t, …, Â^{(L-1)}_t).

        Discrete actions may come as ints / int sequences (fastest) or numpy arrays;
        continuous ones as arrays of shape (d,) and (L-1, d).
        """
        resolved: dict[int, bool | float] = {}
        penalty = 0.0
        if self.discrete:
            executed = int(executed)
            for k, entry in enumerate(self._past, start=1):  # entry made at t-k
                if entry[0][k - 1] != executed:
                    penalty += self._weights[k - 1]
                    entry[1] = False
                resolved[k + 1] = entry[1]
            if self.horizon > 1:
                self._past.appendleft([[int(f) for f in forecasts], True])
        else:
            for k, entry in enumerate(self._past, start=1):
                m = mismatch(entry[0][k - 1], executed, False)
                penalty += self._weights[k - 1] * m
                entry[1] += m
                resolved[k + 1] = entry[1]
            if self.horizon > 1:
                self._past.appendleft([np.asarray(forecasts), 0.0])
        return -penalty, resolved
