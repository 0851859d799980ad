"""The κ scaling rule: hand-computed cases and a measured reward scale on a toy env."""

import pytest

from forl_ma.forl.kappa import random_reward_scale, suggest_kappa
from forl_ma.testing import ToyEnv


def test_suggest_kappa_bounds_the_worst_step_penalty_hand_computed():
    # L = 5, β = 1: four forecasts per step; share 0.2 of a scale of 2.0 -> 0.4 / 4 = 0.1
    assert suggest_kappa(2.0, horizon=5, beta=1.0, share=0.2) == pytest.approx(0.1)
    # β = 0.5, L = 3: weights 1 + 0.5 = 1.5; 0.3 * 1.0 / 1.5 = 0.2
    assert suggest_kappa(1.0, horizon=3, beta=0.5, share=0.3) == pytest.approx(0.2)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(reward_scale=1.0, horizon=1), "horizon"),
        (dict(reward_scale=0.0, horizon=5), "reward_scale"),
        (dict(reward_scale=float("nan"), horizon=5), "reward_scale"),
        (dict(reward_scale=1.0, horizon=5, beta=0.0), "beta"),
        (dict(reward_scale=1.0, horizon=5, share=-1.0), "share"),
    ],
)
def test_suggest_kappa_rejects_bad_input(kwargs, match):
    with pytest.raises(ValueError, match=match):
        suggest_kappa(**kwargs)


def test_random_reward_scale_is_the_mean_absolute_reward_per_agent_step():
    # the toy pays every agent 1.0 per step, across episode resets
    assert random_reward_scale(lambda: ToyEnv(length=7), steps=50, seed=3) == pytest.approx(1.0)
