"""The κ scaling rule: hand-computed cases and a measured reward scale on a toy env."""

import pytest

from forl_ma.forl.kappa import random_return_scale, random_reward_scale, suggest_kappa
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


class _OffsetEnv(ToyEnv):
    """ToyEnv whose discrete agent earns ``offset + 1`` for action 0 and ``offset`` otherwise."""

    def __init__(self, offset: float):
        super().__init__(length=10, agents=("d",))
        self.offset = offset

    def step(self, actions):
        obs, _, terms, truncs, infos = super().step(actions)
        return obs, {"d": self.offset + float(actions["d"] == 0)}, terms, truncs, infos


def test_return_scale_ignores_a_constant_per_step_offset_that_the_abs_reward_scale_counts():
    plain = random_return_scale(lambda: _OffsetEnv(0.0), episodes=40, seed=3)
    shifted = random_return_scale(lambda: _OffsetEnv(-5.0), episodes=40, seed=3)
    assert shifted == pytest.approx(plain) and plain > 0
    # a random action is 0 with p = 1/3: the episode sum of 10 steps has std sqrt(10 · 2/9) -> per step
    assert plain == pytest.approx((10 * 2 / 9) ** 0.5 / 10, rel=0.35)
    assert random_reward_scale(lambda: _OffsetEnv(-5.0), steps=200) > 10 * random_reward_scale(
        lambda: _OffsetEnv(0.0), steps=200
    )
    with pytest.raises(ValueError, match="no return spread"):
        random_return_scale(lambda: ToyEnv(length=4), episodes=3)
