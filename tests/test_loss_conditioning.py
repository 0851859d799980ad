"""Loss Conditioning (eq. 9-10): targets and masks from a hand-built rollout, the loss value,
and the trainer actually using it."""

import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3.common.distributions import DiagGaussianDistribution

from forl_ma.agents.loss_conditioning import executed_entropy, forecast_loss, forecast_targets
from forl_ma.agents.policies import UniformMultiCategoricalDistribution
from forl_ma.forl.layout import ActionLayout


def discrete(n, L):
    return ActionLayout(spaces.Discrete(n), L)


def box(d, L, low=-np.inf, high=np.inf):
    return ActionLayout(spaces.Box(low, high, (d,), np.float32), L)


def test_targets_and_masks_on_hand_built_rollout():
    # T=5 steps, N=2 envs, L=3 (actions stored as (T, N, L)); only element 0 is executed.
    executed = np.array([[0, 5], [1, 6], [2, 7], [3, 8], [4, 9]])
    actions = np.zeros((5, 2, 3), np.float32)
    actions[..., 0] = executed
    actions[..., 1:] = 99  # forecasts must never be used as targets
    starts = np.zeros((5, 2), np.float32)
    starts[0] = 1
    starts[3, 0] = 1  # env 0: a new episode begins at t=3
    targets, mask = forecast_targets(actions, starts, discrete(10, 3))
    assert targets.shape == (5, 2, 2) and mask.shape == (5, 2, 2)
    np.testing.assert_array_equal(targets[0, 0], [1, 2])
    np.testing.assert_array_equal(targets[1, 1], [7, 8])
    # env 0: t=1 -> k=1 target A_2 valid, k=2 target A_3 is in the next episode
    np.testing.assert_array_equal(mask[1, 0], [True, False])
    np.testing.assert_array_equal(mask[2, 0], [False, False])  # t=2: A_3 is already the new episode
    np.testing.assert_array_equal(mask[3, 0], [True, False])  # t=3: A_4 ok, A_5 past the rollout
    np.testing.assert_array_equal(mask[4, 0], [False, False])  # rollout end
    np.testing.assert_array_equal(mask[:, 1, 0], [True, True, True, True, False])
    np.testing.assert_array_equal(mask[:, 1, 1], [True, True, True, False, False])


def test_continuous_targets_are_clipped_executed_actions():
    actions = np.array([[[0.5, 9.0, 9.0, 9.0]], [[2.0, -3.0, 0.0, 0.0]]], np.float32)  # T=2, N=1, L=2, d=2
    targets, mask = forecast_targets(actions, np.zeros((2, 1)), box(2, 2, -1.0, 1.0))
    np.testing.assert_allclose(targets[0, 0, 0], [1.0, -1.0])  # SB3 stores unclipped samples
    assert mask[0, 0, 0] and not mask[1, 0, 0]


def test_forecast_loss_discrete_hand_computed():
    # L=3, n=2, B=2. Uniform logits -> CE = ln 2 for every head.
    dist = UniformMultiCategoricalDistribution(2, 3).proba_distribution(th.zeros(2, 6))
    targets = th.tensor([[0, 1], [1, 1]])
    mask = th.tensor([[True, True], [True, False]])
    loss, per_k = forecast_loss(dist, targets, mask, discrete(2, 3), beta=0.5)
    assert per_k.tolist() == pytest.approx([np.log(2), np.log(2)])
    assert loss.item() == pytest.approx(np.log(2) * (1 + 0.5))
    # a confident correct head has ~0 CE
    logits = th.tensor([[0.0, 0.0, 20.0, -20.0, -20.0, 20.0]])
    dist = UniformMultiCategoricalDistribution(2, 3).proba_distribution(logits)
    loss, _ = forecast_loss(dist, th.tensor([[0, 1]]), th.tensor([[True, True]]), discrete(2, 3), 1.0)
    assert loss.item() < 1e-6
    assert executed_entropy(dist, discrete(2, 3)).item() == pytest.approx(np.log(2))


def test_forecast_loss_continuous_is_squared_error_of_means():
    dist = DiagGaussianDistribution(4)
    mean = th.tensor([[0.0, 0.0, 1.0, 2.0]])  # L=2, d=2: forecast mean for t+1 = (1, 2)
    dist.proba_distribution(mean, th.zeros(4))
    loss, per_k = forecast_loss(dist, th.tensor([[[0.0, 0.0]]]), th.tensor([[True]]), box(2, 2), 1.0)
    assert loss.item() == pytest.approx(1.0 + 4.0)


def test_masked_horizon_contributes_zero():
    dist = UniformMultiCategoricalDistribution(2, 2).proba_distribution(th.zeros(3, 4))
    loss, per_k = forecast_loss(dist, th.zeros(3, 1, dtype=th.long), th.zeros(3, 1, dtype=th.bool), discrete(2, 2), 1.0)
    assert loss.item() == 0.0


def test_uniform_multicategorical_matches_sb3_multicategorical():
    from stable_baselines3.common.distributions import MultiCategoricalDistribution

    th.manual_seed(0)
    logits = th.randn(5, 12)
    ours = UniformMultiCategoricalDistribution(4, 3).proba_distribution(logits)
    ref = MultiCategoricalDistribution([4, 4, 4]).proba_distribution(logits)
    actions = th.randint(0, 4, (5, 3))
    th.testing.assert_close(ours.log_prob(actions), ref.log_prob(actions))
    th.testing.assert_close(ours.entropy(), ref.entropy())
    th.testing.assert_close(ours.mode(), ref.mode())
    assert len(ours.distribution) == 3
