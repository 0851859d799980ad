"""Lipschitz proxy Q (paper section 4.2): Q(s, s') = ‖p(·|s') − p(·|s)‖ / ‖s' − s‖ for nearby s, s'.

Choices made here (the paper leaves them open):

* **neighbourhood**: s are recorded states (up to ``n_samples`` drawn uniformly from the
  split); s' = s + ε with ε_i ~ N(0, (σ·std_i)²), std_i the per-component standard deviation of
  the recorded states (σ = ``sigma``, default 0.05); components with zero spread are not
  perturbed. For a FoRL agent only the env part of the observation is perturbed, the
  forecast feedback is kept as recorded, so every agent is perturbed in the same space.
* **output**: p(·|s) is the probability vector of the *executed* action (discrete; for a FoRL
  policy the first head of its MultiDiscrete distribution) or the action mean (continuous;
  the first d components for a FoRL policy).
* **norms**: L2 on the probability (or mean) vectors; L2 on the state difference measured in
  standardised units, ‖(s' − s) / std‖₂ (``state_metric="standardized"``, the default, so Q does
  not depend on the units of the observation components) or in raw units
  (``state_metric="raw"``).
* Q is the mean over the sampled pairs; the median and 90th percentile are reported too.
"""

from __future__ import annotations

import numpy as np

from forl_ma.forl.layout import ActionLayout
from forl_ma.probes.dataset import AgentTrajectories
from forl_ma.probes.policies import ProbePolicy

__all__ = ["lipschitz_proxy", "policy_output_vector"]


def policy_output_vector(policy: ProbePolicy, inputs: np.ndarray, dim: int | None = None) -> np.ndarray:
    """p(·|s) as a vector per row: executed-head probabilities or action mean."""
    out = policy.act(np.asarray(inputs, dtype=np.float32))
    if out.probs is not None:
        p = np.asarray(out.probs, dtype=np.float64)
        return ActionLayout.executed_head(p) if p.ndim == 3 else p  # FoRL (B, L, n): A_t's head
    if out.mean is not None:
        m = np.asarray(out.mean, dtype=np.float64)
        return ActionLayout.executed_head(m.reshape(len(m), -1, dim)) if dim else m  # (B, L·d) → A_t's d
    raise ValueError(f"policy {policy.name!r} exposes neither action probabilities nor an action mean")


def lipschitz_proxy(
    policy: ProbePolicy,
    data: AgentTrajectories,
    n_samples: int = 2000,
    sigma: float = 0.05,
    state_metric: str = "standardized",
    action_dim: int | None = None,
    seed: int = 0,
    batch_size: int = 4096,
) -> dict:
    """Q of ``policy`` around the recorded states of ``data``.

    Returns:
        {"Q": mean, "median", "p90", "n", "sigma", "state_metric", "output_norm": "l2"}.
    """
    data.require_nonempty("dataset for the Lipschitz proxy")
    if not policy.markov:
        raise ValueError(f"policy {policy.name!r} is not a function of the observation; Q is undefined")
    if state_metric not in ("standardized", "raw"):
        raise ValueError(f"state_metric must be 'standardized' or 'raw', got {state_metric!r}")
    if sigma <= 0:
        raise ValueError("sigma must be > 0")
    rng = np.random.default_rng(seed)
    obs = np.asarray(data.obs, dtype=np.float64)
    std = obs.std(axis=0)
    scale = np.where(std > 1e-8, std, 0.0)
    if not np.any(scale > 0):
        raise ValueError("all recorded states are identical: no spread to define a neighbourhood")
    idx = rng.choice(len(data), size=min(n_samples, len(data)), replace=False)
    s = obs[idx]
    eps = rng.standard_normal(s.shape) * sigma * scale
    s2 = s + eps
    if data.policy_obs is not None:
        base = np.asarray(data.policy_obs[idx], dtype=np.float64)
        d = obs.shape[1]
        in1, in2 = base.copy(), base.copy()
        in1[:, :d], in2[:, :d] = s, s2
    else:
        in1, in2 = s, s2
    qs = []
    for b in range(0, len(idx), batch_size):
        p1 = policy_output_vector(policy, in1[b : b + batch_size], action_dim)
        p2 = policy_output_vector(policy, in2[b : b + batch_size], action_dim)
        num = np.linalg.norm(p2 - p1, axis=1)
        diff = eps[b : b + batch_size]
        if state_metric == "standardized":
            diff = diff / np.where(scale > 0, scale, 1.0)
        den = np.linalg.norm(diff, axis=1)
        qs.append(num / np.maximum(den, 1e-12))
    q = np.concatenate(qs)
    return {
        "Q": float(q.mean()),
        "median": float(np.median(q)),
        "p90": float(np.quantile(q, 0.9)),
        "n": int(len(q)),
        "sigma": float(sigma),
        "state_metric": state_metric,
        "output_norm": "l2",
    }
