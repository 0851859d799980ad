"""Lipschitz proxy Q on policies with known constants; nearest-neighbour state-visitation test."""

import math

import numpy as np
import pytest
import torch

from forl_ma.probes.dataset import ActionSpec, AgentTrajectories
from forl_ma.probes.lipschitz import lipschitz_proxy
from forl_ma.probes.policies import CallablePolicy
from forl_ma.probes.state_visitation import nearest_neighbours, state_visitation_test
from forl_ma.probes.transformer import TransformerConfig
from forl_ma.testing.scripted_policies import iid_policy, linear_gaussian_policy, linear_softmax_policy

torch.set_num_threads(1)


def _traj(obs, actions=None, **kw):
    N = len(obs)
    return AgentTrajectories(
        obs=np.asarray(obs, np.float32),
        actions=np.zeros(N, int) if actions is None else actions,
        episode=np.zeros(N, int),
        t=np.arange(N),
        **kw,
    )


def test_q_linear_gaussian_mean_equals_its_gain():
    rng = np.random.default_rng(0)
    c = 0.7
    data = _traj(2.0 * rng.standard_normal((3000, 3)))
    pol = linear_gaussian_policy(c * np.eye(3))
    raw = lipschitz_proxy(pol, data, n_samples=1000, state_metric="raw")
    assert raw["Q"] == pytest.approx(c, rel=1e-4)  # ‖c·δ‖ / ‖δ‖ = c for every pair
    std = lipschitz_proxy(pol, data, n_samples=1000)  # per standard deviation (≈ 2) of the states
    assert std["Q"] == pytest.approx(c * 2.0, rel=0.05)
    assert std["state_metric"] == "standardized" and std["output_norm"] == "l2"


def test_q_linear_softmax_matches_the_analytic_jacobian():
    # logits (a·s, 0) at s ≈ 0: p = (1/2, 1/2), dp/ds = (a/4, -a/4) -> ‖Δp‖₂/|Δs| = √2·a/4
    a = 2.0
    data = _traj(1e-3 * np.random.default_rng(1).standard_normal((2000, 1)))
    q = lipschitz_proxy(linear_softmax_policy(np.array([[a], [0.0]])), data, n_samples=500, state_metric="raw")
    assert q["Q"] == pytest.approx(math.sqrt(2) * a / 4, rel=0.01)
    # a smoother policy (smaller gain) has a proportionally smaller Q
    q2 = lipschitz_proxy(linear_softmax_policy(np.array([[a / 4], [0.0]])), data, n_samples=500, state_metric="raw")
    assert q2["Q"] == pytest.approx(q["Q"] / 4, rel=0.01)


def test_q_perturbs_only_the_env_part_of_a_forl_observation():
    rng = np.random.default_rng(2)
    obs = rng.standard_normal((500, 2))
    fb = rng.uniform(size=(500, 4))
    data = _traj(obs, policy_obs=np.concatenate([obs, fb], 1).astype(np.float32))
    only_feedback = CallablePolicy(lambda o: np.zeros(len(o), int), probs_fn=lambda o: np.tanh(o[:, 2:]), batched=True)
    assert lipschitz_proxy(only_feedback, data, n_samples=200)["Q"] == pytest.approx(0.0, abs=1e-12)


def test_q_bad_inputs():
    data = _traj(np.random.default_rng(0).standard_normal((50, 2)))
    with pytest.raises(ValueError, match="not a function of the observation"):
        lipschitz_proxy(iid_policy(2), data)
    with pytest.raises(ValueError, match="neither action probabilities nor an action mean"):
        lipschitz_proxy(CallablePolicy(lambda o: 0), data)
    with pytest.raises(ValueError, match="no spread"):
        lipschitz_proxy(linear_softmax_policy(np.ones((2, 2))), _traj(np.zeros((10, 2))))
    with pytest.raises(ValueError, match="empty"):
        lipschitz_proxy(linear_softmax_policy(np.ones((2, 2))), _traj(np.zeros((0, 2))))


def test_nearest_neighbours_brute_force():
    rng = np.random.default_rng(3)
    ref, q = rng.standard_normal((300, 4)), rng.standard_normal((77, 4))
    idx, dist = nearest_neighbours(ref, q, chunk=10)
    d = ((q[:, None] - ref[None]) ** 2).sum(-1)
    assert np.array_equal(idx, d.argmin(1))
    assert np.allclose(dist, np.sqrt(d.min(1)), atol=1e-4)
    with pytest.raises(ValueError, match="same d"):
        nearest_neighbours(ref, q[:, :3])


def _two_region_agent(n_eps, seed, T=20):
    """Episodes either in region +5 (actions cycle 0..3, forecastable) or region -5 (iid)."""
    rng = np.random.default_rng(seed)
    obs, act = [], []
    for e in range(n_eps):
        good = e % 2 == 0
        o = rng.standard_normal((T, 2)) * 0.3
        o[:, 0] += 5.0 if good else -5.0
        a = (np.arange(T) + rng.integers(4)) % 4 if good else rng.integers(4, size=T)
        obs.append(o)
        act.append(a)
    N = n_eps * T
    return AgentTrajectories(
        obs=np.concatenate(obs).astype(np.float32),
        actions=np.concatenate(act),
        episode=np.arange(N) // T,
        t=np.arange(N) % T,
    )


def test_state_visitation_matched_subset_picks_the_visited_region():
    tr, va, te = _two_region_agent(80, 0), _two_region_agent(16, 1), _two_region_agent(30, 2)
    b = _two_region_agent(10, 3)
    b = b.subset(np.where(b.obs[:, 0] > 0)[0])  # agent B only visits the forecastable region
    cfg = TransformerConfig(emb_dim=32, nhead=4, num_layers=1, dim_feedforward=64, max_epochs=10, patience=3)
    res = state_visitation_test(tr, va, te, b, ActionSpec("discrete", n=4), horizons=(2,), use_hidden=False, cfg=cfg)
    assert res["variant"] == "SAP"
    assert res["n_matched"] == len(b)
    # all matches lie in the cycle region: right except at episode starts (random cycle offset,
    # 1 step in 20) -> ≈ 0.95; the full set is half iid -> ≈ (0.95 + 1/16) / 2
    assert res["matched"][2] >= 0.85
    assert res["full"][2] < 0.7
    assert res["matched"][2] > res["full"][2] + 0.25
