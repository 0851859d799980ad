"""Settings of the TERL baseline (paper appendix D) as a frozen, validated value.

:class:`TERLSpec` is stored in :attr:`forl_ma.runs.config.RunConfig.terl` (``config.json`` →
``terl``) and read by :class:`forl_ma.baselines.terl.TERLRewardVecEnv`; its fields are the
``forl-ma train`` flags ``--alpha``, ``--predictor-lr`` and so on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["TERLSpec"]


@dataclass(frozen=True)
class TERLSpec:
    """TERL's predictability reward r* = r_env + α·log q(a_t | z_t, z_{t+1}, a_{t−1}).

    Attributes:
        alpha: α ≥ 0, weight of the log-likelihood bonus [reward units per nat].
        predictor_arch: hidden layer sizes of the predictor q (paper: 256, 256).
        predictor_lr: Adam learning rate of q (paper: 1e-4).
        predictor_batch: minibatch size of q's updates (paper: 32).
        predictor_every: env steps (transitions, all env copies together) between updates
            of q (paper: 1000).
        predictor_epochs: epochs per update; one epoch is predictor_every / predictor_batch
            minibatches drawn from the replay buffer (paper: 8).
        predictor_buffer: replay buffer capacity [transitions].
    """

    alpha: float = 0.01
    predictor_arch: tuple[int, ...] = (256, 256)
    predictor_lr: float = 1e-4
    predictor_batch: int = 32
    predictor_every: int = 1000
    predictor_epochs: int = 8
    predictor_buffer: int = 100_000

    def __post_init__(self) -> None:
        if isinstance(self.alpha, bool) or not isinstance(self.alpha, (int, float)) or not math.isfinite(self.alpha):
            raise ValueError(f"alpha must be a finite number, got {self.alpha!r}")
        if self.alpha < 0:
            raise ValueError(f"alpha must be ≥ 0, got {self.alpha!r}")
        object.__setattr__(self, "alpha", float(self.alpha))
        arch = self.predictor_arch
        if isinstance(arch, (str, bytes)) or not all(_positive_int(n) for n in arch):
            raise ValueError(f"predictor_arch must be a list of layer sizes ≥ 1, got {arch!r}")
        object.__setattr__(self, "predictor_arch", tuple(arch))
        lr = self.predictor_lr
        if isinstance(lr, bool) or not isinstance(lr, (int, float)) or not (math.isfinite(lr) and lr > 0):
            raise ValueError(f"predictor_lr must be > 0, got {lr!r}")
        object.__setattr__(self, "predictor_lr", float(lr))
        for name in ("predictor_batch", "predictor_every", "predictor_epochs", "predictor_buffer"):
            if not _positive_int(getattr(self, name)):
                raise ValueError(f"{name} must be an integer ≥ 1, got {getattr(self, name)!r}")


def _positive_int(value: object) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value >= 1
