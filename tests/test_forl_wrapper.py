"""The FoRL wrapper: augmented spaces (eq. 4-6), observation feedback (eq. 7), RC reward (eq. 8),
IF bookkeeping, channel publishing, pass-through of other agents, and clear errors."""

import math

import numpy as np
import pytest
from gymnasium import spaces

from forl_ma.forl import ForecastLedger, ForecastSpec, FoRLWrapper, rc_reward, rc_weights
from forl_ma.testing.toy_envs import ToyEnv


def test_augmented_spaces():
    env = FoRLWrapper(ToyEnv(), horizon=4)
    assert env.action_space("d") == spaces.MultiDiscrete([3, 3, 3, 3])
    box = env.action_space("c")
    assert box.shape == (8,)
    np.testing.assert_array_equal(box.low, -np.ones(8))
    # obs: 2 env entries + (L-1) one-hot slots of 3 (discrete) / (L-1)*2 raw values (continuous)
    assert env.observation_space("d").shape == (2 + 3 * 3,)
    assert env.observation_space("c").shape == (2 + 3 * 2,)
    assert env.action_space("d") is env.action_space("d")
    assert FoRLWrapper(ToyEnv(), horizon=4, feedback=False).observation_space("d") == spaces.Box(
        -100, 100, (2,), np.float32
    )


def test_rc_reward_hand_computed_discrete_with_kappa_beta_and_episode_start():
    # L=3, κ=0.5, β=0.5. Announcements of agent 'd' (executed first):
    # t0: (0, 1, 2)   t1: (1, 1, 0)   t2: (2, 0, 0)   t3: (0, 0, 0)
    env = FoRLWrapper(ToyEnv(length=10, agents=("d",)), horizon=3, kappa=0.5, beta=0.5)
    env.reset(seed=0)
    seq = [(0, 1, 2), (1, 1, 0), (2, 0, 0), (0, 0, 0)]
    r_pred = []
    for a in seq:
        _, rew, _, _, info = env.step({"d": np.array(a)})
        r_pred.append(info["d"]["r_pred"])
        assert rew["d"] == pytest.approx(1.0 + info["d"]["r_pred"])
        assert info["d"]["r_env"] == 1.0
    # t0: no earlier forecasts -> 0
    # t1: A=1; 1-step forecast from t0 = 1 (match)                         -> 0
    # t2: A=2; 1-step from t1 = 1 (miss: 0.5), 2-step from t0 = 2 (match)   -> -0.5
    # t3: A=0; 1-step from t2 = 0 (match), 2-step from t1 = 0 (match)       -> 0
    assert r_pred == pytest.approx([0.0, 0.0, -0.5, 0.0])
    # after a reset, earlier forecasts no longer count
    env.reset()
    _, _, _, _, info = env.step({"d": np.array([1, 1, 1])})
    assert info["d"]["r_pred"] == 0.0


def test_rc_reward_two_step_miss_uses_beta():
    env = FoRLWrapper(ToyEnv(length=10, agents=("d",)), horizon=3, kappa=2.0, beta=0.25)
    env.reset()
    env.step({"d": np.array([0, 0, 0])})
    env.step({"d": np.array([0, 1, 1])})
    _, _, _, _, info = env.step({"d": np.array([2, 0, 0])})
    # A_2 = 2; 1-step forecast from t1 = 1 (miss, κ=2), 2-step from t0 = 0 (miss, κβ = 0.5)
    assert info["d"]["r_pred"] == pytest.approx(-(2.0 + 0.5))


def test_rc_reward_continuous_uses_l2_norm():
    env = FoRLWrapper(ToyEnv(length=10, agents=("c",)), horizon=2, kappa=1.0)
    env.reset()
    env.step({"c": np.array([0.0, 0.0, 0.3, 0.4], np.float32)})  # forecasts (0.3, 0.4) for t+1
    _, _, _, _, info = env.step({"c": np.array([0.0, 0.0, 0.0, 0.0], np.float32)})
    assert info["c"]["r_pred"] == pytest.approx(-0.5, abs=1e-6)  # ‖(0.3,0.4) − (0,0)‖ = 0.5
    assert info["c"]["forecast_errors"] == {2: pytest.approx(0.5, abs=1e-6)}


def test_rc_reward_function_direct():
    # κ = 0.2, β = 0.5, L = 4: weights κβ^{k-1} = 0.2, 0.1, 0.05
    weights = rc_weights(4, kappa=0.2, beta=0.5)
    np.testing.assert_allclose(weights, [0.2, 0.1, 0.05])
    assert rc_reward([1.0, 0.0, 1.0], weights) == pytest.approx(-(0.2 + 0.2 * 0.25))
    assert rc_reward([0.5, 2.0], weights) == pytest.approx(-(0.2 * 0.5 + 0.1 * 2.0))  # continuous mismatches
    assert rc_reward([], weights) == 0.0


def test_observation_feedback_contents():
    env = FoRLWrapper(ToyEnv(length=10), horizon=3)
    obs, _ = env.reset()
    assert np.all(obs["d"][2:] == 0) and np.all(obs["c"][2:] == 0)  # zeros after reset
    obs, _, _, _, _ = env.step({"d": np.array([0, 2, 1]), "c": np.array([0.1, 0.2, 0.3, 0.4, -0.5, -0.6], np.float32)})
    # discrete: one-hot of forecasts (2, 1) -> [0,0,1, 0,1,0]
    np.testing.assert_array_equal(obs["d"][2:], [0, 0, 1, 0, 1, 0])
    np.testing.assert_allclose(obs["c"][2:], [0.3, 0.4, -0.5, -0.6], rtol=1e-6)
    env_part, fb = env.split_observation("d", obs["d"])
    np.testing.assert_array_equal(env_part, [1.0, 0.0])
    assert fb.shape == (6,)
    assert env.observation_space("d").contains(obs["d"]) and env.observation_space("c").contains(obs["c"])


def test_only_executed_action_reaches_env_and_infos_carry_forecast():
    inner = ToyEnv(length=10)
    env = FoRLWrapper(inner, horizon=3)
    env.reset()
    _, _, _, _, info = env.step({"d": np.array([2, 0, 1]), "c": np.zeros(6, np.float32)})
    assert inner.received[-1]["d"] == 2
    assert inner.received[-1]["c"].shape == (2,)
    np.testing.assert_array_equal(info["d"]["forecast"], [2, 0, 1])
    assert info["c"]["forecast"].shape == (3, 2)
    assert info["d"]["sim_time"] == 3.0  # the env's own info survives


def test_if_hits_bookkeeping_matches_definition():
    # L=3; announcements a_t; executed A_t = a_t[0]
    seq = [(0, 1, 1), (1, 1, 0), (1, 2, 2), (2, 2, 2)]
    ledger = ForecastLedger(ForecastSpec(horizon=3, kappa=0.0), discrete=True)
    resolved = [ledger.record(a[0], np.array(a[1:]))[1] for a in seq]
    assert resolved[0] == {}
    assert resolved[1] == {2: True}  # t0's 1-step forecast 1 == A_1
    # at t2 (A=1): t1's 1-step forecast 1 -> IF(2) hit for t1; t0's window (0,1,1) vs (0,1,1) -> IF(3) hit
    assert resolved[2] == {2: True, 3: True}
    # at t3 (A=2): t2's forecast 2 -> hit; t1's window (1,1,0) vs (1,1,2) -> miss
    assert resolved[3] == {2: True, 3: False}


def test_not_chosen_agents_pass_through_untouched():
    inner = ToyEnv()
    env = FoRLWrapper(inner, horizon=3, agents=["d"])
    assert env.action_space("c") is inner.action_space("c")
    assert env.observation_space("c") is inner.observation_space("c")
    env.reset()
    act = np.array([0.5, -0.5], np.float32)
    obs, rew, _, _, info = env.step({"d": np.array([0, 0, 0]), "c": act})
    assert inner.received[-1]["c"] is act
    assert "r_pred" not in info["c"] and rew["c"] == 1.0 and obs["c"].shape == (2,)


def test_channel_receives_one_message_per_step_before_env_advances():
    published = []

    class Recorder:
        def publish(self, message):
            published.append((message, len(inner.received)))

    inner = ToyEnv(length=5, agents=("d",))
    env = FoRLWrapper(inner, horizon=3, channel=Recorder(), step_length=3.0)
    env.reset()
    env.step({"d": np.array([1, 2, 0])})
    env.step({"d": np.array([0, 0, 0])})
    assert len(published) == 2
    msg, received_before = published[0]
    assert received_before == 0  # published before the env stepped
    assert msg.sender == "d" and msg.step_length == 3.0 and msg.time == 0.0
    np.testing.assert_array_equal(msg.actions, [1, 2, 0])
    assert published[1][0].time == 3.0  # the env's sim_time at that decision


@pytest.mark.parametrize(
    "actions, error, match",
    [
        ({"d": np.array([0, 0, 0]), "c": np.zeros(6), "zz": 1}, KeyError, "zz"),
        ({"c": np.zeros(6, np.float32)}, KeyError, "missing action for FoRL agent 'd'"),
        ({"d": np.array([0, 3, 0]), "c": np.zeros(6, np.float32)}, ValueError, "outside its space"),
        ({"d": np.array([0, 0]), "c": np.zeros(6, np.float32)}, ValueError, "outside its space"),
        ({"d": np.array([0, 0, 0]), "c": np.full(6, 2.0, np.float32)}, ValueError, "outside its space"),
        ({"d": np.array([0, 0, 0]), "c": np.array([0, 0, np.nan, 0, 0, 0], np.float32)}, ValueError, "NaN"),
        ({"d": np.array([0.0, np.nan, 0.0]), "c": np.zeros(6, np.float32)}, ValueError, "NaN"),
    ],
)
def test_bad_actions_raise_clear_errors(actions, error, match):
    env = FoRLWrapper(ToyEnv(), horizon=3)
    env.reset()
    with pytest.raises(error, match=match):
        env.step(actions)


def test_bad_construction_raises_clear_errors():
    class DictActionEnv(ToyEnv):
        def action_space(self, agent):
            return spaces.Dict({"x": spaces.Discrete(2)})

    with pytest.raises(TypeError, match=r"agent 'd'.*Dict"):
        FoRLWrapper(DictActionEnv(), horizon=2)
    with pytest.raises(KeyError, match="nobody"):
        FoRLWrapper(ToyEnv(), horizon=2, agents=["nobody"])
    for kwargs, match in [
        ({"horizon": 0}, "horizon"),
        ({"horizon": 2, "kappa": -1}, "kappa"),
        ({"horizon": 2, "beta": 0.0}, "beta"),
        ({"horizon": 2, "kappa": math.nan}, "kappa"),
        ({"horizon": 2, "channel": object()}, "publish"),
    ]:
        with pytest.raises((ValueError, TypeError), match=match):
            FoRLWrapper(ToyEnv(), **kwargs)


def test_env_action_mask_constrains_only_the_executed_slot():
    class MaskedToy(ToyEnv):
        def step(self, actions):
            obs, rew, term, trunc, infos = super().step(actions)
            for a in infos:
                infos[a]["action_mask"] = np.array([1, 0, 1], np.int8)
            return obs, rew, term, trunc, infos

    env = FoRLWrapper(MaskedToy(length=4, agents=("d",)), horizon=3)
    env.reset()
    _, _, _, _, info = env.step({"d": np.array([0, 0, 0])})
    mask = info["d"]["action_mask"]
    assert len(mask) == 3
    np.testing.assert_array_equal(mask[0], [1, 0, 1])
    np.testing.assert_array_equal(mask[1], [1, 1, 1])
    sample = env.action_space("d").sample(mask=mask)
    assert sample[0] != 1


def test_announcement_carries_probabilities_into_the_published_message_only():
    from forl_ma.forl import Announcement

    published = []

    class Recorder:
        def publish(self, message):
            published.append(message)

    env = FoRLWrapper(ToyEnv(length=5, agents=("d",)), horizon=3, channel=Recorder())
    env.reset()
    env.step({"d": Announcement(np.array([1, 2, 0]), np.array([0.9, 0.6, 0.3]))})
    env.step({"d": np.array([1, 1, 1])})
    np.testing.assert_allclose(published[0].probabilities, [0.9, 0.6, 0.3])
    np.testing.assert_array_equal(published[0].actions, [1, 2, 0])
    assert published[1].probabilities is None
    with pytest.raises(ValueError, match=r"in \[0, 1\]"):
        env.step({"d": Announcement(np.array([1, 1, 1]), np.array([0.5, 1.5, 0.1]))})
