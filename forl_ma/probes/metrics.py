"""Forecast metrics: sequence accuracy / error (eq. 2-3), IF from announcements, bzip2 bits per
action (compression C, section 4.2) and the variable-length (thresholded) forecast of Figure 4b.

Conventions used throughout ``forl_ma.probes``:

* a *sample* is a step t of an episode; its forecast of horizon h is the sequence
  (Â_t, Â_{t+1}, ..., Â_{t+h-1}) compared with the executed (A_t, ..., A_{t+h-1}). This is
  eq. 2 with its index shifted (the paper's history H_{<=t} includes S_t but not A_t, so the
  paper's A_{t+1:t+L} and our A_{t:t+h-1} are the same window), the form IF(h) uses too
  (docs/glossary.md);
* a sample exists only where t+h-1 lies inside the same (recorded) episode;
* discrete sequences have shape (N, h) (integers); continuous ones (N, h, d).
"""

from __future__ import annotations

import bz2
import math
from collections.abc import Sequence

import numpy as np

from forl_ma.forl.outcomes import IFWindow

__all__ = [
    "acc_seq",
    "err_seq",
    "bits_per_action",
    "valid_starts",
    "future_windows",
    "internal_forecast",
    "variable_length_forecast",
]


def _as_pair(predicted, actual) -> tuple[np.ndarray, np.ndarray]:
    p = np.asarray(predicted)
    a = np.asarray(actual)
    if p.shape != a.shape:
        raise ValueError(f"predicted and actual must have the same shape, got {p.shape} and {a.shape}")
    if p.ndim < 2:
        raise ValueError(f"expected sequences of shape (N, h) or (N, h, d), got shape {p.shape}")
    if p.shape[0] == 0:
        raise ValueError("no samples: predicted/actual are empty (N = 0)")
    return p, a


def acc_seq(predicted, actual) -> float:
    """Full-sequence accuracy Acc_seq(h), eq. 2: the share of samples whose whole predicted
    sequence equals the actual one.

    Args:
        predicted: (N, h) discrete forecasts (or (N, h, d): all components must match).
        actual: same shape, the executed actions.
    Returns:
        a fraction in [0, 1] (not percent).
    """
    p, a = _as_pair(predicted, actual)
    eq = p == a
    return float(eq.reshape(eq.shape[0], -1).all(axis=1).mean())


def err_seq(predicted, actual) -> float:
    """Accumulated sequence error Err_seq(h), eq. 3: mean over samples of
    Σ_{k} ‖Â_k − A_k‖₂ (continuous actions, in the action's own units).

    Args:
        predicted: (N, h, d) forecasts; (N, h) is read as d = 1.
        actual: same shape.
    """
    p, a = _as_pair(predicted, actual)
    p = p.astype(np.float64)
    a = a.astype(np.float64)
    if p.ndim == 2:
        p, a = p[..., None], a[..., None]
    dist = np.sqrt(((p - a) ** 2).sum(axis=-1))  # (N, h)
    return float(dist.sum(axis=1).mean())


def bits_per_action(actions, n: int | None = None, low=None, high=None, bins: int = 256) -> float:
    """Compression measure C: bzip2 (level 9) bits per action of a recorded action sequence.

    Encoding (documented choice):

    * discrete actions (1-D integer array, or a list of per-episode arrays, concatenated in
      order): one byte per action (``n`` ≤ 256 required; two bytes little-endian up to 65536);
    * continuous actions ((N, d) float array): each component is quantized into ``bins``
      (≤ 256) uniform bins over [low, high] (defaults: the data's min and max per component),
      one byte per component; bits are reported per action *vector*.

    The result is 8 · len(bzip2(bytes)) / N. For iid uniform actions over n it lies slightly
    above log2(n) and stays there on long sequences: bzip2's BWT + MTF + Huffman stages lose a
    per-symbol amount on random data (measured with 200k-1M actions: +0.24 bits for n = 2,
    +0.17 for n = 4, +0.07 for n = 16); a constant or periodic sequence goes to almost 0 as N
    grows. Absolute values therefore depend on this encoding (the paper's C ≈ 3.2 bits for a
    4-action LunarLander policy, above log2 4 = 2, must use another one); compare agents with
    the same encoding only.
    """
    if isinstance(actions, (list, tuple)) and len(actions) > 0 and np.ndim(actions[0]) >= 1:
        arr = np.concatenate([np.asarray(a) for a in actions], axis=0)
    else:
        arr = np.asarray(actions)
    if arr.size == 0 or arr.shape[0] == 0:
        raise ValueError("bits_per_action: empty action sequence")
    n_actions = arr.shape[0]
    if np.issubdtype(arr.dtype, np.integer) or arr.dtype == bool:
        if arr.ndim != 1:
            raise ValueError(f"discrete actions must be 1-D (N,), got shape {arr.shape}")
        hi = int(arr.max()) + 1 if n is None else int(n)
        if arr.min() < 0:
            raise ValueError("discrete actions must be non-negative integers")
        if hi <= 256:
            data = arr.astype(np.uint8).tobytes()
        elif hi <= 65536:
            data = arr.astype("<u2").tobytes()
        else:
            raise ValueError(f"discrete action space too large for the byte encoding (n = {hi})")
    else:
        if arr.ndim == 1:
            arr = arr[:, None]
        if arr.ndim != 2:
            raise ValueError(f"continuous actions must have shape (N, d), got {arr.shape}")
        if not 2 <= bins <= 256:
            raise ValueError("bins must be in [2, 256]")
        lo = arr.min(axis=0) if low is None else np.broadcast_to(np.asarray(low, dtype=np.float64), arr.shape[1:])
        hi_ = arr.max(axis=0) if high is None else np.broadcast_to(np.asarray(high, dtype=np.float64), arr.shape[1:])
        span = np.where(hi_ - lo > 0, hi_ - lo, 1.0)
        q = np.floor((np.clip(arr, lo, hi_) - lo) / span * bins)
        q = np.clip(q, 0, bins - 1).astype(np.uint8)
        data = q.tobytes()
    return 8.0 * len(bz2.compress(data, 9)) / n_actions


def valid_starts(episode: np.ndarray, h: int) -> np.ndarray:
    """Indices i of a flat per-step array such that i, i+1, ..., i+h-1 lie in the same episode.

    Args:
        episode: (N,) episode id per step; steps of one episode are contiguous and in order.
    Raises:
        ValueError: if no step has h steps left in its episode (horizon longer than episodes).
    """
    episode = np.asarray(episode)
    if episode.ndim != 1 or episode.shape[0] == 0:
        raise ValueError("episode ids must be a non-empty 1-D array")
    if h < 1:
        raise ValueError(f"horizon must be >= 1, got {h}")
    n = episode.shape[0]
    if h > n:
        raise ValueError(f"horizon h={h} is longer than the whole dataset ({n} steps)")
    idx = np.arange(n - h + 1)
    ok = episode[idx] == episode[idx + h - 1]
    out = idx[ok]
    if out.size == 0:
        longest = int(np.max(np.unique(episode, return_counts=True)[1]))
        raise ValueError(f"horizon h={h} is longer than every episode in the data (longest has {longest} steps)")
    return out


def future_windows(values: np.ndarray, starts: np.ndarray, h: int) -> np.ndarray:
    """values[starts[j] + k] for k < h, shape (len(starts), h, *values.shape[1:])."""
    return values[starts[:, None] + np.arange(h)[None, :]]


def internal_forecast(forecasts, actions, episode, h: int) -> float:
    """IF(h): share of steps t whose announced sequence (A_t, Â_{t+1}, ..., Â_{t+h-1}) equals
    the executed (A_t, ..., A_{t+h-1}) (discrete), or Err_seq(h) of the announcements
    (continuous, float forecasts). Defined for h ≤ L. The window rule is the one the FoRL
    wrapper's ledger applies online (:class:`forl_ma.forl.outcomes.IFWindow`); element 0 is the
    executed action by definition.

    Args:
        forecasts: (N, L) discrete or (N, L, d) continuous; row t is what was announced at t
            (element 0 = executed A_t, element k = forecast for t+k).
        actions: (N,) or (N, d) executed actions, same step order.
        episode: (N,) episode ids (contiguous).
    """
    f = np.asarray(forecasts)
    a = np.asarray(actions)
    if f.shape[0] != a.shape[0] or f.shape[0] != np.asarray(episode).shape[0]:
        raise ValueError(
            f"forecasts ({f.shape[0]}), actions ({a.shape[0]}) and episode ids "
            f"({np.asarray(episode).shape[0]}) must have the same number of steps"
        )
    if f.ndim < 2:
        raise ValueError(f"forecasts must have shape (N, L) or (N, L, d), got {f.shape}")
    L = f.shape[1]
    if h > L:
        raise ValueError(f"IF(h) is defined for h <= L; got h={h} with announcements of length L={L}")
    starts = valid_starts(episode, h)
    window = IFWindow(discrete=bool(np.issubdtype(f.dtype, np.integer)))
    return float(np.mean(window.over(f[starts, :h], future_windows(a, starts, h))))


def variable_length_forecast(
    forecasts,
    forecast_probs,
    actions,
    episode,
    thresholds: Sequence[float] = (0.0, 0.5, 0.7, 0.9, 0.95, 0.99),
    horizons: Sequence[int] | None = None,
) -> dict:
    """The thresholded (variable-length) forecast of Figure 4b, discrete actions.

    At step t the announced sequence is kept up to horizon h if every *forecast* slot
    k = 1..h-1 has probability ≥ τ under the policy (the probability the policy assigned to the
    announced action in that slot). Slot 0 is the executed action and is not thresholded (it
    always matches). For each τ and h the function reports

    * ``retention[τ][h]``: share of (valid) steps t whose sequence is kept up to h;
    * ``accuracy[τ][h]``: full-sequence accuracy (eq. 2) among the kept steps (NaN if none).

    Args:
        forecasts: (N, L) announced actions.
        forecast_probs: (N, L) their probabilities.
    Returns:
        {"thresholds": [...], "horizons": [...], "retention": {τ: {h: x}}, "accuracy": {...}}.
    """
    f = np.asarray(forecasts)
    p = np.asarray(forecast_probs, dtype=np.float64)
    a = np.asarray(actions)
    if f.shape != p.shape:
        raise ValueError(f"forecasts {f.shape} and forecast_probs {p.shape} must have the same shape")
    if f.ndim != 2:
        raise ValueError("the variable-length forecast is defined for discrete announcements (N, L)")
    L = f.shape[1]
    horizons = list(range(1, L + 1)) if horizons is None else [int(h) for h in horizons]
    out: dict = {"thresholds": [float(t) for t in thresholds], "horizons": horizons, "retention": {}, "accuracy": {}}
    for tau in thresholds:
        ret, acc = {}, {}
        for h in horizons:
            if h > L:
                raise ValueError(f"horizon h={h} exceeds the announcement length L={L}")
            starts = valid_starts(episode, h)
            ok = (p[starts, 1:h] >= tau).all(axis=1) if h > 1 else np.ones(len(starts), bool)
            ret[h] = float(ok.mean())
            if ok.any():
                s = starts[ok]
                acc[h] = acc_seq(f[s, :h], future_windows(a, s, h))
            else:
                acc[h] = math.nan
        out["retention"][float(tau)] = ret
        out["accuracy"][float(tau)] = acc
    return out
