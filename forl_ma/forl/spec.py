"""The FoRL settings as frozen, validated values: one home for their defaults.

:class:`ForecastSpec` is what the env side needs (the wrapper and its ledger): the horizon L,
RC's κ and β (eq. 8) and whether the previous forecasts are fed back into the observation
(eq. 7). :class:`LossConditioningSpec` is what the learner needs on top (eq. 9–10). Both are
handed intact from the command line through the run config to the wrapper and the trainer;
nothing copies their fields by hand.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: heads that SB3's entropy bonus covers: all L heads (SB3's joint entropy) or A_t's head only
ENTROPY_HEADS = ("all", "executed")


def _finite(name: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} must be a number, got {type(value).__name__} {value!r}")
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return float(value)


@dataclass(frozen=True)
class ForecastSpec:
    """What a FoRL agent announces and how it is rewarded for keeping its word.

    Attributes:
        horizon: L ≥ 1, actions announced per step, the executed A_t included (eq. 4) [steps].
        kappa: κ ≥ 0, RC penalty per mismatching forecast (eq. 8) [reward units].
        beta: β ∈ (0, 1], decay over forecast distance, shared by RC (eq. 8) and LC (eq. 10).
        feedback: append the previous step's L−1 forecasts to the observation (eq. 7);
            False is the FoRL_-FAO ablation.
    """

    horizon: int = 5
    kappa: float = 0.1
    beta: float = 1.0
    feedback: bool = True

    def __post_init__(self) -> None:
        if isinstance(self.horizon, bool) or not isinstance(self.horizon, (int, np.integer)) or self.horizon < 1:
            raise ValueError(f"horizon must be an integer ≥ 1, got {self.horizon!r}")
        object.__setattr__(self, "horizon", int(self.horizon))
        kappa, beta = _finite("kappa", self.kappa), _finite("beta", self.beta)
        if kappa < 0:
            raise ValueError(f"kappa must be ≥ 0, got {kappa!r}")
        if not 0 < beta <= 1:
            raise ValueError(f"beta must be in (0, 1], got {beta!r}")
        if not isinstance(self.feedback, bool):
            raise TypeError(f"feedback must be True or False, got {self.feedback!r}")
        object.__setattr__(self, "kappa", kappa)
        object.__setattr__(self, "beta", beta)


@dataclass(frozen=True)
class LossConditioningSpec:
    """The learner's forecast loss (eq. 10) on top of its RL loss.

    Attributes:
        lam: λ ≥ 0, weight of the forecast loss Σ_k β^{k−1} CE(q^{(k)}_t, A_{t+k}) (eq. 10).
        entropy_heads: ``"all"`` (SB3's entropy bonus on all L heads) or ``"executed"``
            (on A_t's head only, so the forecast heads are not pushed away from it).
    """

    lam: float = 0.5
    entropy_heads: str = "all"

    def __post_init__(self) -> None:
        lam = _finite("lam", self.lam)
        if lam < 0:
            raise ValueError(f"lam must be ≥ 0, got {lam!r}")
        if self.entropy_heads not in ENTROPY_HEADS:
            raise ValueError(f"entropy_heads must be one of {ENTROPY_HEADS}, got {self.entropy_heads!r}")
        object.__setattr__(self, "lam", lam)
