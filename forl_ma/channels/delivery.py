"""Delivery models: what happens to one message on its way to one receiver.

A delivery model is a sequence of stages applied, in order, once per (message, receiver)
pair when the message is published. Each stage sees ``(message, receiver, arrival)`` —
``arrival`` is the simulation time [s] at which the copy reaches the receiver, starting at
``message.time`` — and returns the (possibly shortened) message and (possibly later) arrival,
or ``None`` to drop the copy. Stages:

- :class:`Perfect`: identity (the default when a channel gets no stages).
- :class:`Latency`: ``arrival += seconds`` [sim s]; a copy never arrives before
  ``message.time + seconds``.
- :class:`Loss`: drops the copy with probability ``p``, drawn once per (message, receiver) from
  a seeded ``numpy.random.Generator``.
- :class:`HorizonCap`: keeps at most ``steps`` announced steps (the executed one included).
- :class:`ConfidenceFilter`: truncates the sequence at the first *forecast* step (k ≥ 1) whose
  probability is below ``tau`` (paper section 4 / A.2.1: thresholding forecast likelihoods).

Compose them: ``Channel([Latency(1.0), Loss(0.1, seed=0), HorizonCap(5), ConfidenceFilter(0.6)])``.
Order matters only where stages interact (a ``Loss`` after a stage that drops copies draws
fewer numbers). A custom stage subclasses :class:`DeliveryStage`; the channel checks that it
returns a Forecast from the same sender and never an arrival before ``message.time``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

from forl_ma.channels.message import Forecast

__all__ = [
    "DeliveryStage",
    "Perfect",
    "Latency",
    "Loss",
    "HorizonCap",
    "ConfidenceFilter",
    "as_stages",
]


class DeliveryStage:
    """Base class of a delivery stage. Subclasses override :meth:`apply`."""

    def apply(self, message: Forecast, receiver: str, arrival: float) -> tuple[Forecast, float] | None:
        """Return ``(message, arrival)`` as delivered to ``receiver``, or None when dropped."""
        raise NotImplementedError

    def reset(self, seed: int | None = None) -> None:
        """Called by :meth:`Channel.reset`; stateless stages ignore it."""

    def __repr__(self) -> str:
        fields = ", ".join(f"{k}={v!r}" for k, v in vars(self).items() if not k.startswith("_"))
        return f"{type(self).__name__}({fields})"


class Perfect(DeliveryStage):
    """Every copy arrives at once (at ``message.time``) and complete."""

    def apply(self, message, receiver, arrival):
        return message, arrival


class Latency(DeliveryStage):
    """Fixed transmission latency ``seconds`` [sim s, ≥ 0]: arrival = message.time + seconds."""

    def __init__(self, seconds: float):
        seconds = float(seconds)
        if not math.isfinite(seconds) or seconds < 0.0:
            raise ValueError(f"Latency(seconds) must be finite and >= 0 s, got {seconds!r}")
        self.seconds = seconds

    def apply(self, message, receiver, arrival):
        return message, arrival + self.seconds


class Loss(DeliveryStage):
    """Drops each (message, receiver) copy independently with probability ``probability``.

    Args:
        probability: loss rate in [0, 1].
        seed: an int seed, a ``numpy.random.Generator`` (shared, used as is) or None (fresh
            entropy). One uniform draw is made per copy that reaches this stage, so a run is
            reproducible given the seed and the order of publishes and subscriptions.
    """

    def __init__(self, probability: float, seed: int | np.random.Generator | None = None):
        probability = float(probability)
        if not (0.0 <= probability <= 1.0):  # also rejects NaN
            raise ValueError(f"Loss(probability) must lie in [0, 1], got {probability!r}")
        self.probability = probability
        self._seed = seed
        self._rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)

    def apply(self, message, receiver, arrival):
        if self._rng.random() < self.probability:
            return None
        return message, arrival

    def reset(self, seed: int | None = None) -> None:
        """Re-seed when ``seed`` is given; otherwise keep the generator's state running
        (so consecutive episodes see different loss patterns, as in Gymnasium's reset)."""
        if seed is not None:
            self._rng = np.random.default_rng(seed)


class HorizonCap(DeliveryStage):
    """Delivers at most ``steps`` announced steps (≥ 1; 1 = the executed action only)."""

    def __init__(self, steps: int):
        if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 1:
            raise ValueError(f"HorizonCap(steps) must be an integer >= 1, got {steps!r}")
        self.steps = int(steps)

    def apply(self, message, receiver, arrival):
        return message.truncated(self.steps), arrival


class ConfidenceFilter(DeliveryStage):
    """Truncates a forecast at its first unconfident forecast step.

    With probabilities ``p`` (shape (L,)), let k* be the smallest k ≥ 1 with ``p[k] < tau``;
    the delivered message keeps steps ``0 .. k*-1``. Later steps are dropped too, even if
    confident, because a receiver reads step k as "the action in force from
    ``time + k * step_length``": removing a middle step would shift the ones after it.
    Step 0 is the executed action (a decision already taken, not a forecast) and is always
    kept, so a delivered message is never empty and always supersedes older ones.

    Args:
        tau: threshold in [0, 1]; ``tau = 0`` keeps everything.
        missing: what to do with a message that carries no probabilities: ``"keep"`` (the
            default: deliver it whole — e.g. a scripted controller's plan, which it will
            execute) or ``"executed_only"`` (deliver step 0 only).
    """

    def __init__(self, tau: float, missing: str = "keep"):
        tau = float(tau)
        if not (0.0 <= tau <= 1.0):
            raise ValueError(f"ConfidenceFilter(tau) must lie in [0, 1], got {tau!r}")
        if missing not in ("keep", "executed_only"):
            raise ValueError(f"ConfidenceFilter(missing=) must be 'keep' or 'executed_only', got {missing!r}")
        self.tau = tau
        self.missing = missing

    def apply(self, message, receiver, arrival):
        probs = message.probabilities
        if probs is None:
            return (message if self.missing == "keep" else message.truncated(1)), arrival
        low = np.flatnonzero(probs[1:] < self.tau)
        if low.size == 0:
            return message, arrival
        return message.truncated(int(low[0]) + 1), arrival


def as_stages(delivery: DeliveryStage | Iterable[DeliveryStage] | None) -> tuple[DeliveryStage, ...]:
    """Normalise a channel's ``delivery`` argument to a tuple of stages (None → perfect)."""
    if delivery is None:
        return ()
    if isinstance(delivery, DeliveryStage):
        return (delivery,)
    stages = tuple(delivery)
    for stage in stages:
        if not isinstance(stage, DeliveryStage):
            raise TypeError(f"delivery stages must be DeliveryStage instances, got {stage!r}")
    return stages
