"""Loss Conditioning (paper eq. 9–10): forecast targets from a rollout and the forecast loss.

L_LC = L_RL + λ · L_forecast, with
L_forecast = Σ_{k=1}^{L-1} β^{k-1} · E_t[ CE(q_t^{(k)}, A_{t+k}) ]        (discrete)
                                      E_t[ ‖μ_t^{(k)} − A_{t+k}‖²₂ ]        (continuous).

The target A_{t+k} is the action *executed* k steps later in the same rollout (element 0 of
the augmented action at t+k, clipped to the primitive bounds for continuous actions). A target
is masked out when t+k lies past the rollout's end or in a later episode than t. Each E_t is a
mean over the unmasked samples of the minibatch (a horizon k with no valid sample adds 0).
"""

from __future__ import annotations

import numpy as np
import torch as th
from stable_baselines3.common.distributions import DiagGaussianDistribution, Distribution


def forecast_targets(
    actions: np.ndarray,
    episode_starts: np.ndarray,
    horizon: int,
    action_size: int,
    discrete: bool,
    low: np.ndarray | None = None,
    high: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Build the LC targets and masks of one rollout.

    Args:
        actions: augmented actions as stored by SB3, shape (T, N, L) (discrete) or (T, N, L·d).
        episode_starts: shape (T, N); 1 where the observation at t is an episode's first.
        horizon: L. action_size: d (ignored for discrete).
        low, high: primitive Box bounds, shape (d,), to clip executed continuous actions.
    Returns:
        targets: (T, N, L-1) int64, or (T, N, L-1, d) float32: ``targets[t, n, k-1] = A_{t+k}``.
        mask: (T, N, L-1) bool, True where the target exists (same episode, inside the rollout).
    """
    T, N = episode_starts.shape
    if discrete:
        executed = actions[..., 0].astype(np.int64)  # (T, N)
        targets = np.zeros((T, N, horizon - 1), dtype=np.int64)
    else:
        executed = actions[..., :action_size].astype(np.float32)
        if low is not None:
            executed = np.clip(executed, low, high)
        targets = np.zeros((T, N, horizon - 1, action_size), dtype=np.float32)
    mask = np.zeros((T, N, horizon - 1), dtype=bool)
    starts_so_far = np.cumsum(episode_starts > 0.5, axis=0)  # (T, N)
    for k in range(1, horizon):
        if k >= T:
            break
        targets[: T - k, :, k - 1] = executed[k:]
        # no episode start in (t, t+k]  <=>  cumulative count unchanged between t and t+k
        mask[: T - k, :, k - 1] = starts_so_far[k:] == starts_so_far[: T - k]
    return targets, mask


def forecast_loss(
    distribution: Distribution,
    targets: th.Tensor,
    mask: th.Tensor,
    horizon: int,
    beta: float,
) -> tuple[th.Tensor, th.Tensor]:
    """Eq. 9 on a minibatch.

    Args:
        distribution: the policy's distribution over augmented actions for the minibatch
            (multi-categorical with L heads, or diagonal Gaussian over L·d).
        targets: (B, L-1) long or (B, L-1, d) float. mask: (B, L-1) bool.
    Returns:
        (loss, per_k) where per_k[k-1] is the masked mean CE / squared error at horizon k.
    """
    maskf = mask.float()
    if isinstance(distribution, DiagGaussianDistribution):
        d = targets.shape[-1]
        mean = distribution.distribution.mean.reshape(-1, horizon, d)[:, 1:]  # (B, L-1, d)
        per_sample = ((mean - targets) ** 2).sum(dim=-1)  # (B, L-1)
    else:
        logp = forecast_logits(distribution, horizon)[:, 1:]  # (B, L-1, n), normalised log-probs
        per_sample = -logp.gather(-1, targets.long().unsqueeze(-1)).squeeze(-1)  # (B, L-1)
    counts = maskf.sum(dim=0)
    per_k = (per_sample * maskf).sum(dim=0) / counts.clamp(min=1.0)
    weights = beta ** th.arange(horizon - 1, dtype=per_k.dtype, device=per_k.device)
    return (weights * per_k).sum(), per_k.detach()


def forecast_logits(distribution: Distribution, horizon: int) -> th.Tensor:
    """Normalised logits (log-probabilities) of every head of a multi-categorical
    distribution, shape (B, L, n); torch's ``Categorical`` stores them normalised."""
    joint = getattr(distribution, "joint", None)
    if joint is not None:
        return joint.logits
    return th.stack([c.logits for c in distribution.distribution], dim=1)


def executed_entropy(distribution: Distribution, horizon: int) -> th.Tensor:
    """Entropy of the executed action's distribution only (head 0), shape (B,)."""
    if isinstance(distribution, DiagGaussianDistribution):
        ent = distribution.distribution.entropy()  # (B, L·d)
        d = ent.shape[-1] // horizon
        return ent[:, :d].sum(dim=-1)
    logp = forecast_logits(distribution, horizon)[:, 0]
    return -(logp.exp() * logp).sum(dim=-1)
