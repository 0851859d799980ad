"""Reward terms and their combination (paper, appendix A.2).

All three terms are non-positive and per signal (its incoming lanes):

- ``waiting`` = −Σ_{seconds of the decision interval} (vehicles with speed < 0.1 m/s)
  [veh·s]: −1 per waiting vehicle per simulated second (3 per decision at ``delta_t = 3``);
- ``braking`` = −Σ_vehicles max(0, −a − 2.5) [m/s²], the deceleration beyond 2.5 m/s²,
  sampled at the decision instant over the vehicles on the incoming lanes;
- ``co2`` = −CO2 emitted on the incoming lanes during the interval [g] (SUMO's HBEFA model).

Default combination :func:`weighted_reward` with :data:`DEFAULT_WEIGHTS`:
``r = scale · (1·waiting + 1·braking + 0.1·co2)`` — a waiting vehicle-second costs as much as
10 g of CO2 (a car idles at roughly 1 g/s), so waiting dominates. ``scale`` defaults to 1.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Protocol, runtime_checkable

import numpy as np

from forl_ma.envs.tsc.measurements import SignalMeasurement

_sum = np.add.reduce
HARD_BRAKE_MS2 = 2.5  #: deceleration above which braking is penalised [m/s²]
DEFAULT_WEIGHTS: dict[str, float] = {"waiting": 1.0, "braking": 1.0, "co2": 0.1}


def reward_terms(m: SignalMeasurement, hard_brake_ms2: float = HARD_BRAKE_MS2) -> dict[str, float]:
    """The three non-positive terms (module docstring) for one signal's measurement."""
    a = m.vehicle_accel
    hard = a[a < -hard_brake_ms2] if a.size else a
    excess = float(-_sum(hard) - hard_brake_ms2 * hard.size) if hard.size else 0.0
    return {  # (np.add.reduce is what ndarray.sum calls, without its Python layers)
        "waiting": -float(_sum(m.waiting_veh_s)),
        "braking": -excess,
        "co2": -float(_sum(m.co2_mg)) / 1000.0,
    }


def weighted_reward(
    terms: Mapping[str, float], weights: Mapping[str, float] = DEFAULT_WEIGHTS, scale: float = 1.0
) -> float:
    """``scale · Σ_k weights[k] · terms[k]`` (terms missing from ``weights`` count 0)."""
    return float(scale * sum(w * terms.get(k, 0.0) for k, w in weights.items()))


@runtime_checkable
class RewardFunction(Protocol):
    """What the env asks of a reward function: one light's reward for one decision."""

    def __call__(self, terms: Mapping[str, float], measurement: SignalMeasurement) -> float:
        """Reward from the light's :func:`reward_terms` and its raw measurement."""


class PaperReward:
    """The paper's reward (appendix A.2): :func:`weighted_reward` of the three terms.

    Args:
        weights: weight per term (default :data:`DEFAULT_WEIGHTS`).
        scale: factor on the weighted sum.
    """

    def __init__(self, weights: Mapping[str, float] = DEFAULT_WEIGHTS, scale: float = 1.0) -> None:
        self.weights = dict(weights)
        self.scale = float(scale)

    def __call__(self, terms: Mapping[str, float], measurement: SignalMeasurement) -> float:
        return weighted_reward(terms, self.weights, self.scale)
