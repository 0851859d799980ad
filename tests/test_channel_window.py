"""A message outside the channel's time window is rejected (or dropped and counted) without
breaking any receiver (issue 12: one Forecast at t = 1e300 made every receiver fail)."""

from __future__ import annotations

import math

import pytest

from forl_ma.channels import Channel, Forecast, Latency, OutOfWindowError


def fc(sender, t, actions=(1, 2, 0)):
    return Forecast(sender, time=t, step_length=3.0, actions=list(actions))


def channel(**kw):
    ch = Channel(Latency(1.0), **kw)
    ch.subscribe("fleet")
    ch.subscribe("other", senders=["tls1"])
    return ch


def test_far_future_message_is_rejected_and_receivers_keep_working():
    ch = channel()
    ch.publish(fc("tls0", 30.0))
    ch.publish(fc("tls1", 30.0))
    with pytest.raises(OutOfWindowError, match=r"1e\+300.*max_lead_s=86400"):
        ch.publish(fc("tls0", 1e300))
    assert ch.latest("fleet", "tls0", now=31.0).time == 30.0
    assert ch.latest("other", "tls1", now=31.0).time == 30.0
    ch.publish(fc("tls0", 33.0, (0, 0, 0)))
    assert ch.latest("fleet", "tls0", now=34.0).actions.tolist() == [0, 0, 0]


def test_drop_mode_counts_and_changes_nothing():
    ch = channel(out_of_window="drop")
    ch.publish(fc("tls1", 3.0))
    assert ch.publish(fc("tls1", 1e300)) == 0
    assert ch.dropped == 1
    assert ch.latest("other", "tls1", now=4.0).time == 3.0
    assert ch.in_flight("other") == 0
    ch.reset()
    assert ch.dropped == 0


def test_first_message_of_an_episode_is_checked_against_the_start_time():
    ch = channel()
    with pytest.raises(OutOfWindowError):
        ch.publish(fc("tls0", 1e300))
    ch.reset(start_time=200_000.0)  # a scenario that begins on day 3
    assert ch.publish(fc("tls0", 200_003.0)) == 2 - 1  # "other" listens to tls1 only
    assert ch.latest("fleet", "tls0", now=200_004.0).time == 200_003.0


def test_the_window_follows_the_receivers_clock_and_can_be_widened_or_switched_off():
    ch = channel(max_lead_s=10.0)
    ch.latest("fleet", "tls0", now=100.0)  # a receiver at t = 100 s
    ch.publish(fc("tls0", 109.0))
    with pytest.raises(OutOfWindowError):
        ch.publish(fc("tls0", 150.0))
    unlimited = channel(max_lead_s=math.inf)
    unlimited.publish(fc("tls0", 1e300))  # the old behaviour, when asked for
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="max_lead_s"):
            Channel(max_lead_s=bad)
    with pytest.raises(ValueError, match="out_of_window"):
        Channel(out_of_window="ignore")
    with pytest.raises(ValueError, match="start_time"):
        ch.reset(start_time=math.inf)
