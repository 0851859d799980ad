"""How an announced forecast is scored: the per-forecast mismatch (eq. 8's term), the IF(h)
window (eq. 2 / eq. 3 applied to the agent's own announcements) and their running means.

An *IF(h) window* belongs to a step s: the announced (A_s, Â^{(1)}_s, …, Â^{(h-1)}_s) against the
executed (A_s, A_{s+1}, …, A_{s+h-1}), all inside one episode. Its outcome is folded from the
mismatches m_j = mismatch(Â^{(j)}_s, A_{s+j}), j = 1..h-1 (element 0 is executed, so it always
matches): a hit (no m_j ≠ 0) for discrete actions, the accumulated error Σ_j m_j (Err_seq's
sum) for continuous ones. IF(h) is the mean outcome over windows. :class:`IFWindow` is that fold;
the online ledger (:class:`~forl_ma.forl.ledger.ForecastLedger`, one element per step) and the
offline metric (:func:`forl_ma.probes.metrics.internal_forecast`, vectorised over windows) both
use it. :class:`ForecastStats` is the one accumulator of outcomes into IF(h) / ERR(h).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = ["mismatch", "mismatch_batch", "IFWindow", "ForecastStats"]


def mismatch(forecast: np.ndarray | int, action: np.ndarray | int, discrete: bool) -> float:
    """Eq. 8's per-forecast term for one forecast: 1{Â ≠ A} (discrete) or ‖Â − A‖₂ (continuous)."""
    if discrete:
        return 0.0 if forecast == action else 1.0
    return float(np.linalg.norm(np.asarray(forecast, dtype=np.float64) - np.asarray(action, dtype=np.float64)))


def mismatch_batch(forecasts: np.ndarray, actions: np.ndarray, discrete: bool) -> np.ndarray:
    """:func:`mismatch` of M forecasts at once: (M,) ints or (M, d) floats → (M,) float64."""
    if discrete:
        return (np.asarray(forecasts) != np.asarray(actions)).astype(np.float64)
    diff = np.asarray(forecasts, dtype=np.float64) - np.asarray(actions, dtype=np.float64)
    return np.sqrt((diff.reshape(len(diff), -1) ** 2).sum(axis=-1))


class IFWindow:
    """The IF(h) window rule: its outcome folded one forecast element at a time.

    Works on Python scalars (the ledger, one window per call) and on numpy arrays (offline,
    many windows at once).

    Args:
        discrete: hit/miss outcomes (True) or accumulated errors (False).
    """

    def __init__(self, discrete: bool):
        self.discrete = bool(discrete)

    def start(self, count: int | None = None) -> Any:
        """The outcome of a window of length 1 (only A_s): a hit / zero error; ``count`` windows
        at once as an array when given."""
        if count is None:
            return True if self.discrete else 0.0
        return np.ones(count, dtype=bool) if self.discrete else np.zeros(count, dtype=np.float64)

    def extend(self, outcome: Any, m: Any) -> Any:
        """The outcome after one more element with mismatch ``m`` (the window grows h → h+1)."""
        if self.discrete:
            return outcome & (m == 0)
        return outcome + m

    def over(self, forecasts: np.ndarray, actions: np.ndarray) -> Any:
        """Outcomes of windows given whole: ``forecasts[:, j]`` = Â^{(j)}_s and
        ``actions[:, j]`` = A_{s+j} for j = 0..h-1 (shape (M, h) or (M, h, d)) → (M,)."""
        out = self.start(len(forecasts))
        for j in range(1, np.shape(forecasts)[1]):
            out = self.extend(out, mismatch_batch(forecasts[:, j], actions[:, j], self.discrete))
        return out


class ForecastStats:
    """Running means of IF(h) window outcomes per horizon h (training logs, evaluation, tables).

    Feed it the ``{h: outcome}`` dicts the FoRL wrapper puts into ``infos[agent]`` under
    ``"forecast_hits"`` (discrete: bools) or ``"forecast_errors"`` (continuous: floats).
    """

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        self._sums: dict[int, float] = {}
        self._counts: dict[int, int] = {}
        #: True once continuous outcomes (errors) were added
        self.continuous = False

    def add(self, outcomes: Mapping[int, Any], continuous: bool = False) -> None:
        """Add one step's resolved windows ``{h: hit or error}``."""
        self.continuous |= bool(continuous)
        for h, v in outcomes.items():
            self._sums[h] = self._sums.get(h, 0.0) + float(v)
            self._counts[h] = self._counts.get(h, 0) + 1

    def add_info(self, info: Mapping[str, Any]) -> None:
        """Add the outcomes found in one agent's info dict (nothing if it has none)."""
        outcomes = info.get("forecast_hits")
        if outcomes is None and "forecast_errors" in info:
            self.add(info["forecast_errors"], continuous=True)
        elif outcomes:
            self.add(outcomes)

    @property
    def prefix(self) -> str:
        """``"ERR"`` for continuous outcomes, else ``"IF"`` (the metric's name in logs)."""
        return "ERR" if self.continuous else "IF"

    def count(self, h: int) -> int:
        """Number of windows of horizon ``h`` added."""
        return self._counts.get(h, 0)

    def rates(self) -> dict[int, float]:
        """{h: mean outcome}: IF(h) as a fraction in [0, 1] (discrete) or ERR(h) in action units."""
        return {int(h): self._sums[h] / self._counts[h] for h in sorted(self._counts)}
