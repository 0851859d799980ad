"""Metric formulas with hand-computed numbers: Acc_seq (eq. 2), Err_seq (eq. 3), IF, bzip2 C,
the variable-length forecast (Fig. 4b)."""

import math

import numpy as np
import pytest

from forl_ma.probes import acc_seq, bits_per_action, err_seq, internal_forecast, valid_starts, variable_length_forecast


def test_acc_seq_hand_computed():
    pred = np.array([[0, 1], [1, 1], [2, 3], [0, 0]])
    act = np.array([[0, 1], [1, 0], [2, 3], [1, 0]])
    assert acc_seq(pred, act) == pytest.approx(0.5)  # rows 0 and 2 match fully


def test_acc_seq_continuous_shape_all_components():
    pred = np.zeros((2, 3, 2))
    act = np.zeros((2, 3, 2))
    act[1, 2, 1] = 1.0
    assert acc_seq(pred, act) == pytest.approx(0.5)


def test_err_seq_hand_computed():
    pred = np.zeros((2, 2, 2))
    act = np.array([[[3.0, 4.0], [0.0, 0.0]], [[1.0, 0.0], [0.0, 2.0]]])
    # sample 0: 5 + 0 = 5; sample 1: 1 + 2 = 3 -> mean 4
    assert err_seq(pred, act) == pytest.approx(4.0)
    assert err_seq(np.zeros((1, 2)), np.array([[1.0, -2.0]])) == pytest.approx(3.0)  # (N, h) -> d = 1


@pytest.mark.parametrize("fn", [acc_seq, err_seq])
def test_metric_bad_inputs(fn):
    with pytest.raises(ValueError, match="same shape"):
        fn(np.zeros((3, 2)), np.zeros((3, 3)))
    with pytest.raises(ValueError, match="empty"):
        fn(np.zeros((0, 2)), np.zeros((0, 2)))
    with pytest.raises(ValueError, match=r"\(N, h\)"):
        fn(np.zeros(3), np.zeros(3))


def test_bits_per_action_iid_uniform_close_to_log2n():
    rng = np.random.default_rng(0)
    for n in (2, 4, 16):
        a = rng.integers(n, size=200_000)
        c = bits_per_action(a, n=n)
        # bzip2 cannot beat the entropy (up to sampling noise). It does not reach it either: on
        # iid symbols its BWT + MTF + Huffman stages lose a per-symbol amount that does not vanish
        # with length (measured at 200k and 1M actions: +0.24 bits for n = 2, +0.17 for n = 4,
        # +0.07 for n = 16), so the honest band is [log2 n, log2 n + 0.3].
        assert math.log2(n) - 0.01 <= c <= math.log2(n) + 0.3, (n, c)


def test_bits_per_action_regular_sequences_are_cheap():
    cycle = np.tile([0, 1, 2, 3], 50_000)
    assert bits_per_action(cycle) < 0.01
    assert bits_per_action(np.zeros(100_000, dtype=np.int64)) < 0.01
    # per-episode list input is concatenated in order
    assert bits_per_action([cycle[:1000], cycle[1000:]]) == pytest.approx(bits_per_action(cycle))


def test_bits_per_action_continuous_quantized():
    rng = np.random.default_rng(1)
    a = rng.uniform(-1, 1, size=(50_000, 2))
    c = bits_per_action(a, low=-1, high=1)
    assert 15.5 <= c <= 17.5  # two components x 8 bits of iid uniform bytes
    assert bits_per_action(np.zeros((1000, 2))) < 0.5


def test_bits_per_action_bad_inputs():
    with pytest.raises(ValueError, match="empty"):
        bits_per_action(np.array([], dtype=np.int64))
    with pytest.raises(ValueError, match="1-D"):
        bits_per_action(np.zeros((3, 2), dtype=np.int64))


def test_valid_starts_respects_episodes_and_errors():
    ep = np.array([0, 0, 0, 1, 1, 2])
    assert valid_starts(ep, 1).tolist() == [0, 1, 2, 3, 4, 5]
    assert valid_starts(ep, 2).tolist() == [0, 1, 3]
    assert valid_starts(ep, 3).tolist() == [0]
    with pytest.raises(ValueError, match="longer than every episode"):
        valid_starts(ep, 4)
    with pytest.raises(ValueError, match="longer than the whole dataset"):
        valid_starts(ep, 7)
    with pytest.raises(ValueError, match="non-empty"):
        valid_starts(np.array([], dtype=np.int64), 1)


def test_internal_forecast_hand_built_announcements():
    # one episode of 5 steps, L = 3; executed A = 0 1 2 3 0
    actions = np.array([0, 1, 2, 3, 0])
    episode = np.zeros(5, dtype=np.int64)
    forecasts = np.array(
        [
            [0, 1, 2],  # right for h = 1, 2, 3
            [1, 2, 0],  # right for h = 2, wrong at k = 2 (A_3 = 3)
            [2, 0, 0],  # wrong at k = 1
            [3, 0, 9],  # h = 2 right; h = 3 not scored (t+2 outside episode)
            [0, 5, 5],  # only h = 1 scored
        ]
    )
    assert internal_forecast(forecasts, actions, episode, 1) == pytest.approx(1.0)
    assert internal_forecast(forecasts, actions, episode, 2) == pytest.approx(3 / 4)  # steps 0, 1, 3
    assert internal_forecast(forecasts, actions, episode, 3) == pytest.approx(1 / 3)  # step 0 of 0, 1, 2
    with pytest.raises(ValueError, match="h <= L"):
        internal_forecast(forecasts, actions, episode, 4)
    with pytest.raises(ValueError, match="same number of steps"):
        internal_forecast(forecasts[:4], actions, episode, 2)


def test_internal_forecast_does_not_cross_episodes():
    actions = np.array([0, 1, 1, 0])
    episode = np.array([0, 0, 1, 1])
    forecasts = np.array([[0, 1], [1, 1], [1, 0], [0, 0]])  # step 1 "predicts" into the next episode
    assert internal_forecast(forecasts, actions, episode, 2) == pytest.approx(1.0)  # steps 0 and 2 only


def test_internal_forecast_continuous_is_err_seq():
    actions = np.array([[0.0], [1.0], [2.0]])
    forecasts = np.array([[[0.0], [1.5]], [[1.0], [2.0]], [[2.0], [0.0]]], dtype=np.float32)
    # h = 2, starts 0 and 1: errors 0.5 and 0 -> 0.25
    assert internal_forecast(forecasts, actions, np.zeros(3, int), 2) == pytest.approx(0.25)


def test_variable_length_forecast_hand_built():
    actions = np.array([0, 1, 2, 3, 0, 1])
    episode = np.zeros(6, dtype=np.int64)
    forecasts = np.array([[0, 1, 2], [1, 2, 0], [2, 3, 0], [3, 1, 1], [0, 1, 0], [1, 0, 0]])
    probs = np.array(
        [
            [1.0, 0.9, 0.9],
            [1.0, 0.9, 0.4],  # wrong third slot, low confidence
            [1.0, 0.95, 0.9],
            [1.0, 0.3, 0.3],  # wrong second slot, low confidence
            [1.0, 0.9, 0.9],
            [1.0, 0.9, 0.9],
        ]
    )
    out = variable_length_forecast(forecasts, probs, actions, episode, thresholds=(0.0, 0.5), horizons=(1, 2, 3))
    assert out["retention"][0.0] == {1: 1.0, 2: 1.0, 3: 1.0}
    # tau = 0: h = 2 over starts 0..4 -> step 3 wrong -> 4/5; h = 3 over starts 0..3 -> steps 0, 2 right
    assert out["accuracy"][0.0][2] == pytest.approx(4 / 5)
    assert out["accuracy"][0.0][3] == pytest.approx(2 / 4)
    # tau = 0.5: h = 2 keeps 4 of 5 (drops step 3), all right; h = 3 keeps steps 0, 2 of 0..3
    assert out["retention"][0.5][2] == pytest.approx(4 / 5)
    assert out["accuracy"][0.5][2] == pytest.approx(1.0)
    assert out["retention"][0.5][3] == pytest.approx(2 / 4)
    assert out["accuracy"][0.5][3] == pytest.approx(1.0)
    with pytest.raises(ValueError, match="same shape"):
        variable_length_forecast(forecasts, probs[:, :2], actions, episode)
