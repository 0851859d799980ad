"""Forecast message, Channel and delivery stages (issue 4, item 1)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from forl_ma.channels import (
    Channel,
    ConfidenceFilter,
    Forecast,
    HorizonCap,
    Latency,
    Loss,
    Perfect,
    UnknownParticipantError,
)


def fc(time=30.0, actions=(2, 0, 1), sender="tls0", step=3.0, probs=None):
    return Forecast(sender, time, step, np.asarray(actions), probs)


# ----------------------------------------------------------------------------- Forecast
class TestForecast:
    def test_fields_and_horizon(self):
        f = fc(probs=[0.9, 0.8, 0.4])
        assert f.sender == "tls0" and f.time == 30.0 and f.step_length == 3.0
        assert f.horizon == 3 and f.discrete
        assert f.actions.dtype == np.int64 and f.actions.tolist() == [2, 0, 1]
        assert f.probabilities.tolist() == [0.9, 0.8, 0.4]
        assert f.end_time == 39.0  # 30 + 3 steps * 3 s

    def test_continuous(self):
        f = Forecast("car", 1.0, 0.5, [[0.1, -0.2], [0.3, 0.4]])
        assert not f.discrete and f.horizon == 2 and f.actions.shape == (2, 2)
        assert f.actions.dtype == np.float64
        np.testing.assert_array_equal(f.action_at(1.6), [0.3, 0.4])  # step 1 = [1.5, 2.0)

    def test_arrays_are_read_only_copies(self):
        acts = np.array([1, 2, 3])
        probs = np.array([0.5, 0.5, 0.5])
        f = Forecast("a", 0.0, 3.0, acts, probs)
        acts[0] = 9
        probs[0] = 0.0
        assert f.actions[0] == 1 and f.probabilities[0] == 0.5
        with pytest.raises(ValueError):
            f.actions[0] = 5
        with pytest.raises(ValueError):
            f.probabilities[0] = 0.1

    def test_frozen(self):
        f = fc()
        with pytest.raises(AttributeError):
            f.time = 3.0

    def test_action_at_and_covers(self):
        f = fc(time=30.0, actions=(2, 0, 1))
        # step k covers [30 + 3k, 33 + 3k)
        assert f.action_at(29.99) is None and not f.covers(29.99)
        assert f.action_at(30.0) == 2 and f.action_at(32.9) == 2
        assert f.action_at(33.0) == 0
        assert f.action_at(38.99) == 1
        assert f.action_at(39.0) is None and not f.covers(39.0)

    def test_step_index_tolerates_float_rounding(self):
        f = Forecast("a", 0.0, 0.1, [0, 1, 2, 3])
        assert f.step_index(0.1 * 3) == 3  # 0.30000000000000004 / 0.1 -> step 3, not 2

    def test_integral_floats_accepted_as_discrete(self):
        f = Forecast("a", 0.0, 3.0, np.array([1.0, 3.0]))
        assert f.actions.dtype == np.int64 and f.actions.tolist() == [1, 3]

    def test_truncated(self):
        f = fc(actions=(2, 0, 1, 3), probs=[0.9, 0.8, 0.7, 0.6])
        g = f.truncated(2)
        assert g.actions.tolist() == [2, 0] and g.probabilities.tolist() == [0.9, 0.8]
        assert g.time == f.time and g.sender == f.sender
        assert f.truncated(4) is f
        with pytest.raises(ValueError, match="steps >= 1"):
            f.truncated(0)

    def test_equality(self):
        assert fc() == fc()
        assert fc() != fc(actions=(2, 0, 2))
        assert fc() != fc(probs=[1.0, 1.0, 1.0])
        assert hash(fc()) == hash(fc())

    @pytest.mark.parametrize(
        "kwargs, match",
        [
            (dict(actions=[]), "actions is empty"),
            (dict(actions=np.zeros((0, 2))), "actions is empty"),
            (dict(actions=[[0.1, np.nan]]), "NaN"),
            (dict(actions=[0.5, 1.0]), "must be integers"),
            (dict(actions=[1, -1]), ">= 0"),
            (dict(actions=np.zeros((2, 2, 2))), "shape"),
            (dict(actions=["a", "b"]), "dtype"),
            (dict(step_length=0.0), "step_length"),
            (dict(step_length=-3.0), "step_length"),
            (dict(step_length=math.inf), "step_length"),
            (dict(time=math.nan), "time must be finite"),
            (dict(time=math.inf), "time must be finite"),
            (dict(sender=""), "sender"),
            (dict(probabilities=[0.5, 0.5]), "probabilities must have shape \\(3,\\)"),
            (dict(probabilities=[0.5, 1.2, 0.5]), "\\[0, 1\\]"),
            (dict(probabilities=[0.5, -0.1, 0.5]), "\\[0, 1\\]"),
            (dict(probabilities=[0.5, np.nan, 0.5]), "NaN"),
        ],
    )
    def test_invalid(self, kwargs, match):
        args = dict(sender="tls0", time=0.0, step_length=3.0, actions=[0, 1, 2], probabilities=None)
        args.update(kwargs)
        with pytest.raises(ValueError, match=match):
            Forecast(**args)


# ----------------------------------------------------------------------------- Channel
class TestChannelBasics:
    def test_perfect_delivery_is_immediate_and_complete(self):
        ch = Channel()
        ch.subscribe("fleet")
        assert ch.latest("fleet", "tls0", now=29.0) is None
        f = fc(time=30.0, probs=[0.1, 0.1, 0.1])
        assert ch.publish(f) == 1
        assert ch.latest("fleet", "tls0", now=30.0) == f
        assert ch.deliveries("fleet", now=31.0) == {"tls0": f}

    def test_latest_is_newest_per_sender_and_stale_ones_are_kept(self):
        ch = Channel(Perfect())
        ch.subscribe("r")
        a, b = fc(time=30.0), fc(time=33.0, actions=(1,))
        other = fc(time=33.0, sender="tls1")
        for m in (a, b, other):
            ch.publish(m)
        got = ch.deliveries("r", now=33.0)
        assert got == {"tls0": b, "tls1": other}
        # b covers [33, 36); at 50 it is stale but still the newest word from tls0
        assert ch.latest("r", "tls0", now=50.0) == b
        assert not ch.latest("r", "tls0", now=50.0).covers(50.0)

    def test_deliveries_returns_a_copy(self):
        ch = Channel()
        ch.subscribe("r")
        ch.publish(fc())
        d = ch.deliveries("r", 30.0)
        d.clear()
        assert "tls0" in ch.deliveries("r", 30.0)

    def test_sender_filter(self):
        ch = Channel()
        ch.subscribe("west", senders=["tls0"])
        ch.subscribe("east", senders="tls1")
        ch.subscribe("all")
        assert ch.publish(fc(sender="tls0")) == 2  # west + all
        assert ch.deliveries("west", 30.0).keys() == {"tls0"}
        assert ch.deliveries("east", 30.0) == {}
        assert ch.deliveries("all", 30.0).keys() == {"tls0"}

    def test_late_subscriber_gets_only_later_messages(self):
        ch = Channel()
        ch.subscribe("early")
        ch.publish(fc(time=30.0))
        ch.subscribe("late")
        assert ch.latest("late", "tls0", 31.0) is None
        ch.publish(fc(time=33.0))
        assert ch.latest("late", "tls0", 33.0).time == 33.0

    def test_unsubscribe(self):
        ch = Channel()
        ch.subscribe("r")
        ch.unsubscribe("r")
        assert ch.receivers == ()
        assert ch.publish(fc()) == 0
        with pytest.raises(UnknownParticipantError, match="unknown receiver 'r'"):
            ch.deliveries("r", 30.0)


class TestChannelErrors:
    def test_unknown_receiver(self):
        ch = Channel()
        with pytest.raises(UnknownParticipantError, match="unknown receiver 'ghost'"):
            ch.deliveries("ghost", 0.0)
        with pytest.raises(UnknownParticipantError, match="unknown receiver"):
            ch.latest("ghost", "tls0", 0.0)

    def test_unknown_sender_on_declared_channel(self):
        ch = Channel(senders=["tls0"])
        ch.subscribe("r")
        with pytest.raises(UnknownParticipantError, match="unknown sender 'tls9'"):
            ch.publish(fc(sender="tls9"))
        with pytest.raises(UnknownParticipantError, match="unknown sender 'tls9'"):
            ch.subscribe("r2", senders=["tls9"])
        with pytest.raises(UnknownParticipantError, match="unknown sender 'tls9'"):
            ch.latest("r", "tls9", 0.0)
        ch.add_sender("tls9")
        assert ch.publish(fc(sender="tls9")) == 1

    def test_latest_for_unsubscribed_sender(self):
        ch = Channel()
        ch.subscribe("r", senders=["tls0"])
        with pytest.raises(UnknownParticipantError, match="not subscribed to sender 'tls1'"):
            ch.latest("r", "tls1", 0.0)

    def test_malformed_message(self):
        ch = Channel()
        with pytest.raises(TypeError, match="expects a Forecast"):
            ch.publish({"sender": "tls0", "actions": [1]})

    def test_double_subscribe_and_bad_ids(self):
        ch = Channel()
        ch.subscribe("r")
        with pytest.raises(ValueError, match="already subscribed"):
            ch.subscribe("r")
        with pytest.raises(ValueError, match="receiver id"):
            ch.subscribe("")

    def test_time_must_not_go_backwards(self):
        ch = Channel()
        ch.subscribe("r")
        ch.deliveries("r", 40.0)
        with pytest.raises(ValueError, match="must not go backwards"):
            ch.deliveries("r", 39.0)

    def test_query_before_a_published_message_time(self):
        ch = Channel(Latency(1.0))
        ch.subscribe("r")
        ch.publish(fc(time=30.0))
        with pytest.raises(ValueError, match="earlier than a published message"):
            ch.deliveries("r", 29.0)
        with pytest.raises(ValueError, match="finite"):
            ch.deliveries("r", math.nan)

    def test_bad_stage_arguments(self):
        with pytest.raises(ValueError, match="Latency"):
            Latency(-0.5)
        with pytest.raises(ValueError, match="Latency"):
            Latency(math.nan)
        for p in (-0.1, 1.5, math.nan):
            with pytest.raises(ValueError, match="Loss\\(probability\\) must lie in \\[0, 1\\]"):
                Loss(p, seed=0)
        for h in (0, -1, 2.5, True):
            with pytest.raises(ValueError, match="HorizonCap"):
                HorizonCap(h)
        for tau in (-0.01, 1.01, math.nan):
            with pytest.raises(ValueError, match="ConfidenceFilter"):
                ConfidenceFilter(tau)
        with pytest.raises(ValueError, match="missing"):
            ConfidenceFilter(0.5, missing="drop")
        with pytest.raises(TypeError, match="DeliveryStage"):
            Channel([Latency(1.0), "loss"])


# -------------------------------------------------------------------------- delivery models
class TestLatency:
    def test_arrives_exactly_after_latency(self):
        ch = Channel(Latency(1.5))
        ch.subscribe("r")
        f = fc(time=30.0)
        ch.publish(f)
        assert ch.latest("r", "tls0", 30.0) is None
        assert ch.latest("r", "tls0", 31.4) is None
        assert ch.latest("r", "tls0", 31.5) == f  # 30 + 1.5

    def test_never_before_latency_in_a_simulated_run(self):
        # A light publishes every 3 s at fractional times; the receiver polls every 0.25 s.
        latency = 4.0
        ch = Channel(Latency(latency))
        ch.subscribe("r")
        seen: dict[float, float] = {}  # message time -> first time seen
        publish_times = [0.1 + 3.0 * k for k in range(20)]
        now, i = 0.0, 0
        while now < 70.0:
            while i < len(publish_times) and publish_times[i] <= now:
                ch.publish(fc(time=publish_times[i]))
                i += 1
            m = ch.latest("r", "tls0", now)
            if m is not None:
                assert now >= m.time + latency - 1e-9
                seen.setdefault(m.time, now)
            now += 0.25
        # every message was eventually the latest, each first seen within one poll of its arrival
        assert sorted(seen) == publish_times
        for t, first in seen.items():
            assert t + latency <= first + 1e-9 < t + latency + 0.25

    def test_memory_is_bounded_when_receiver_never_polls(self):
        # latency 7 s, one message every 3 s: at most ceil(7/3) = 3 copies can be in flight
        ch = Channel(Latency(7.0))
        ch.subscribe("r")
        for k in range(1000):
            ch.publish(fc(time=3.0 * k))
            assert ch.in_flight("r") <= 3
        # the last one published (t=2997) arrives at 3004; everything older is superseded
        assert ch.latest("r", "tls0", 3004.0).time == 2997.0
        assert ch.in_flight("r") == 0


class TestLoss:
    def _run(self, seed, n=2000, receivers=("a", "b"), p=0.3):
        ch = Channel(Loss(p, seed=seed))
        for r in receivers:
            ch.subscribe(r)
        got = {r: [] for r in receivers}
        for k in range(n):
            ch.publish(fc(time=float(k)))
            for r in receivers:
                m = ch.latest(r, "tls0", float(k))
                got[r].append(m is not None and m.time == float(k))
        return {r: np.array(v) for r, v in got.items()}

    def test_rate_is_about_right(self):
        got = self._run(seed=0)
        loss = 1.0 - np.mean(np.concatenate(list(got.values())))
        # 4000 Bernoulli(0.3) draws: std 0.0072; allow ~5 std
        assert abs(loss - 0.3) < 0.035

    def test_seeded_and_reproducible(self):
        a, b = self._run(seed=7), self._run(seed=7)
        for r in a:
            np.testing.assert_array_equal(a[r], b[r])
        c = self._run(seed=8)
        assert not np.array_equal(a["a"], c["a"])

    def test_decided_once_per_message_and_receiver(self):
        got = self._run(seed=3)
        # receivers lose copies independently, not the same messages
        assert not np.array_equal(got["a"], got["b"])
        # asking again does not re-roll: a lost copy stays lost
        ch = Channel(Loss(0.5, seed=1))
        ch.subscribe("r")
        outcome = []
        for k in range(50):
            ch.publish(fc(time=float(k), actions=(k % 4,)))
            answers = {ch.latest("r", "tls0", float(k) + 0.5 * q) for q in range(3)}
            assert len(answers) == 1
            outcome.append(answers.pop())
        assert any(m is None or m.time < k for k, m in enumerate(outcome))  # some were lost

    def test_extremes(self):
        assert self._run(seed=0, n=200, p=1.0)["a"].sum() == 0
        assert self._run(seed=0, n=200, p=0.0)["a"].all()

    def test_reset_with_seed_replays_the_same_losses(self):
        ch = Channel(Loss(0.5, seed=11))
        ch.subscribe("r")

        def episode():
            out = []
            for k in range(100):
                ch.publish(fc(time=float(k)))
                m = ch.latest("r", "tls0", float(k))
                out.append(m is not None and m.time == float(k))
            return out

        ch.reset(seed=5)
        first = episode()
        ch.reset(seed=5)
        assert episode() == first
        ch.reset()  # no seed: generator keeps running, a different pattern
        assert episode() != first


class TestHorizonCap:
    def test_caps_steps_and_probabilities(self):
        ch = Channel(HorizonCap(2))
        ch.subscribe("r")
        ch.publish(fc(actions=(3, 1, 1, 0, 2), probs=[0.9, 0.8, 0.7, 0.6, 0.5]))
        m = ch.latest("r", "tls0", 30.0)
        assert m.actions.tolist() == [3, 1] and m.probabilities.tolist() == [0.9, 0.8]
        assert m.end_time == 36.0  # 2 steps * 3 s

    def test_cap_one_is_the_executed_action_only(self):
        ch = Channel(HorizonCap(1))
        ch.subscribe("r")
        ch.publish(fc(actions=(3, 1, 1)))
        assert ch.latest("r", "tls0", 30.0).actions.tolist() == [3]

    def test_shorter_message_untouched(self):
        ch = Channel(HorizonCap(10))
        ch.subscribe("r")
        f = fc(actions=(3, 1))
        ch.publish(f)
        assert ch.latest("r", "tls0", 30.0) == f


class TestConfidenceFilter:
    def test_truncates_at_first_unconfident_forecast_step(self):
        ch = Channel(ConfidenceFilter(0.6))
        ch.subscribe("r")
        # step 0 (executed) is kept even at p = 0.2; step 2 (p = 0.5 < 0.6) and everything after
        # it go, including the confident step 3 (keeping it would misalign it to step 2's slot)
        ch.publish(fc(actions=(0, 1, 2, 3), probs=[0.2, 0.9, 0.5, 0.95]))
        m = ch.latest("r", "tls0", 30.0)
        assert m.actions.tolist() == [0, 1] and m.probabilities.tolist() == [0.2, 0.9]

    def test_threshold_is_inclusive(self):
        ch = Channel(ConfidenceFilter(0.6))
        ch.subscribe("r")
        ch.publish(fc(actions=(0, 1, 2), probs=[1.0, 0.6, 0.6]))
        assert ch.latest("r", "tls0", 30.0).horizon == 3

    def test_all_forecasts_unconfident_leaves_executed_action(self):
        ch = Channel(ConfidenceFilter(0.99))
        ch.subscribe("r")
        ch.publish(fc(time=30.0, actions=(0, 1, 2), probs=[1.0, 1.0, 1.0]))
        ch.publish(fc(time=33.0, actions=(1, 2, 3), probs=[0.3, 0.5, 1.0]))
        m = ch.latest("r", "tls0", 33.0)
        assert m.time == 33.0 and m.actions.tolist() == [1]  # supersedes the older forecast

    def test_missing_probabilities(self):
        keep = Channel(ConfidenceFilter(0.9))
        only = Channel(ConfidenceFilter(0.9, missing="executed_only"))
        for ch in (keep, only):
            ch.subscribe("r")
            ch.publish(fc(actions=(0, 1, 2)))
        assert keep.latest("r", "tls0", 30.0).horizon == 3
        assert only.latest("r", "tls0", 30.0).actions.tolist() == [0]


class TestComposition:
    def test_latency_loss_cap_and_filter_together(self):
        stages = [Latency(1.0), Loss(0.5, seed=2), HorizonCap(3), ConfidenceFilter(0.6)]
        ch = Channel(stages)
        ch.subscribe("r")
        delivered = 0
        for k in range(200):
            t = 3.0 * k
            ch.publish(fc(time=t, actions=(0, 1, 2, 3, 0), probs=[0.5, 0.9, 0.7, 0.9, 0.1]))
            assert ch.in_flight("r") <= 1
            m = ch.latest("r", "tls0", t + 0.5)
            assert m is None or m.time <= t - 3.0  # not arrived yet after 0.5 s
            m = ch.latest("r", "tls0", t + 1.0)
            if m is not None and m.time == t:
                delivered += 1
                # cap 3 first: [0, 1, 2]; all forecast steps >= 0.6 -> kept
                assert m.actions.tolist() == [0, 1, 2]
        assert 70 < delivered < 130  # about half survive Loss(0.5)

    def test_order_matters_filter_then_cap(self):
        msg = fc(actions=(0, 1, 2, 3), probs=[1.0, 1.0, 1.0, 0.1])
        a = Channel([ConfidenceFilter(0.5), HorizonCap(2)])
        b = Channel([HorizonCap(2), ConfidenceFilter(0.5)])
        for ch in (a, b):
            ch.subscribe("r")
            ch.publish(msg)
        assert a.latest("r", "tls0", 30.0).actions.tolist() == [0, 1]
        assert b.latest("r", "tls0", 30.0).actions.tolist() == [0, 1]


def test_reset_clears_messages_keeps_subscriptions():
    ch = Channel(Latency(2.0))
    ch.subscribe("r", senders=["tls0"])
    ch.publish(fc(time=100.0))
    ch.deliveries("r", 101.0)
    ch.reset()
    assert ch.receivers == ("r",)
    assert ch.in_flight("r") == 0
    assert ch.deliveries("r", 0.0) == {}  # the clock restarted: time 0 is allowed again
    with pytest.raises(UnknownParticipantError):
        ch.latest("r", "tls1", 0.0)  # the sender filter survived
    ch.reset(clear_subscriptions=True)
    assert ch.receivers == ()


class TestCustomStage:
    def test_a_custom_stage_composes(self):
        from forl_ma.channels import DeliveryStage

        class OnlyTo(DeliveryStage):  # e.g. range-limited V2I: only "near" receivers hear it
            def apply(self, message, receiver, arrival):
                return (message, arrival + 0.2) if receiver == "near" else None

        ch = Channel([OnlyTo(), Latency(0.3)])
        ch.subscribe("near")
        ch.subscribe("far")
        assert ch.publish(fc(time=30.0)) == 1
        assert ch.latest("near", "tls0", 30.4) is None
        assert ch.latest("near", "tls0", 30.5).time == 30.0  # 30 + 0.2 + 0.3
        assert ch.latest("far", "tls0", 40.0) is None

    def test_a_stage_cannot_deliver_early_or_return_garbage(self):
        from forl_ma.channels import DeliveryStage

        class Early(DeliveryStage):
            def apply(self, message, receiver, arrival):
                return message, arrival - 1.0

        class Garbage(DeliveryStage):
            def apply(self, message, receiver, arrival):
                return "oops"

        for stage, err, match in (
            (Early(), ValueError, "before the message's time"),
            (Garbage(), TypeError, "must return"),
        ):
            ch = Channel(stage)
            ch.subscribe("r")
            with pytest.raises(err, match=match):
                ch.publish(fc())


def test_require_finite_names_the_nested_field():
    from forl_ma.utils.validation import require_finite

    assert require_finite("cfg", {"a": [1, 2.5], "b": {"c": True}}) == {"a": [1, 2.5], "b": {"c": True}}
    with pytest.raises(ValueError, match=r"env_kwargs\.glosa\.v_min must be finite"):
        require_finite("env_kwargs", {"glosa": {"v_min": float("nan")}})
    with pytest.raises(ValueError, match=r"x\[1\] must be finite"):
        require_finite("x", [0.0, float("inf")])
    with pytest.raises(ValueError, match="arr must be finite"):
        require_finite("arr", np.array([1.0, np.nan]))
