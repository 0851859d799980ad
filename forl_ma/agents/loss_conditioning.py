"""Loss Conditioning (paper eq. 9–10): forecast targets from a rollout and the forecast loss.

L_LC = L_RL + λ · L_forecast, with
L_forecast = Σ_{k=1}^{L-1} β^{k-1} · E_t[ CE(q_t^{(k)}, A_{t+k}) ]        (discrete)
                                      E_t[ ‖μ_t^{(k)} − A_{t+k}‖²₂ ]        (continuous).

The target A_{t+k} is the action *executed* k steps later in the same rollout (the layout's
executed element of the augmented action at t+k, clipped to the primitive bounds for continuous actions). A target
is masked out when t+k lies past the rollout's end or in a later episode than t. Each E_t is a
mean over the unmasked samples of the minibatch (a horizon k with no valid sample adds 0).
"""

from __future__ import annotations

import numpy as np
import torch as th
from stable_baselines3.common.distributions import DiagGaussianDistribution, Distribution

from forl_ma.forl.layout import ActionLayout


def forecast_targets(
    actions: np.ndarray, episode_starts: np.ndarray, layout: ActionLayout
) -> tuple[np.ndarray, np.ndarray]:
    """Build the LC targets and masks of one rollout.

    Args:
        actions: augmented actions as stored by SB3, shape (T, N, L) (discrete) or (T, N, L·d).
        episode_starts: shape (T, N); 1 where the observation at t is an episode's first.
        layout: the agents' action layout (L, d, and the primitive bounds that executed
            continuous actions are clipped to, as SB3 clips them before the env sees them).
    Returns:
        targets: (T, N, L-1) int64, or (T, N, L-1, d) float32: ``targets[t, n, k-1] = A_{t+k}``.
        mask: (T, N, L-1) bool, True where the target exists (same episode, inside the rollout).
    """
    T, N = episode_starts.shape
    horizon = layout.horizon
    executed = layout.executed(actions)  # (T, N) or (T, N, d)
    if layout.discrete:
        executed = executed.astype(np.int64)
        targets = np.zeros((T, N, horizon - 1), dtype=np.int64)
    else:
        p = layout.primitive
        executed = np.clip(executed.astype(np.float32), p.low_array, p.high_array)
        targets = np.zeros((T, N, horizon - 1, layout.size), dtype=np.float32)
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
    layout: ActionLayout,
    beta: float,
) -> tuple[th.Tensor, th.Tensor]:
    """Eq. 9 on a minibatch.

    Args:
        distribution: the policy's distribution over augmented actions for the minibatch
            (multi-categorical with L heads, or diagonal Gaussian over L·d).
        targets: (B, L-1) long or (B, L-1, d) float. mask: (B, L-1) bool.
        layout: the agents' action layout. beta: β of eq. 9.
    Returns:
        (loss, per_k) where per_k[k-1] is the masked mean CE / squared error at horizon k.
    """
    maskf = mask.float()
    if isinstance(distribution, DiagGaussianDistribution):
        mean = layout.forecasts(distribution.distribution.mean)  # (B, L-1, d)
        per_sample = ((mean - targets) ** 2).sum(dim=-1)  # (B, L-1)
    else:
        logp = layout.forecast_heads(forecast_logits(distribution, layout.horizon))  # (B, L-1, n), log-probs
        per_sample = -logp.gather(-1, targets.long().unsqueeze(-1)).squeeze(-1)  # (B, L-1)
    counts = maskf.sum(dim=0)
    per_k = (per_sample * maskf).sum(dim=0) / counts.clamp(min=1.0)
    weights = th.as_tensor(layout.decay_weights(beta), dtype=per_k.dtype, device=per_k.device)
    return (weights * per_k).sum(), per_k.detach()


def forecast_logits(distribution: Distribution, horizon: int) -> th.Tensor:
    """Normalised logits (log-probabilities) of every head of a multi-categorical
    distribution, shape (B, L, n); torch's ``Categorical`` stores them normalised."""
    joint = getattr(distribution, "joint", None)
    if joint is not None:
        return joint.logits
    return th.stack([c.logits for c in distribution.distribution], dim=1)


def executed_entropy(distribution: Distribution, layout: ActionLayout) -> th.Tensor:
    """Entropy of the executed action's distribution only (head 0), shape (B,)."""
    if isinstance(distribution, DiagGaussianDistribution):
        ent = distribution.distribution.entropy()  # (B, L·d)
        return layout.executed(ent).sum(dim=-1)
    logp = layout.executed_head(forecast_logits(distribution, layout.horizon))
    return -(logp.exp() * logp).sum(dim=-1)
