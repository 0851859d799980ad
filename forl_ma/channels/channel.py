"""The message channel shared by publishers (FoRL wrapper, scripted controllers) and receivers
(GLOSA fleet, coupled learners); docs/architecture.md shows where it sits in one env step.

Time is simulation time [s]. A copy of a message is decided (lost or not, shortened or not,
arrival time) once per (message, receiver) when it is published, by the channel's delivery
stages (:mod:`forl_ma.channels.delivery`). A receiver asks what has *arrived* by ``now``;
per sender it sees the newest arrived message (largest ``message.time``; on a tie the one
published last). Memory per receiver is bounded: the latest message per sender plus the copies
still in flight (those published less than the latency ago).

Time must not go backwards: queries of one receiver use non-decreasing ``now``, and ``now`` is
never earlier than the ``time`` of a message already published (a message stamped ``t`` can
only be published once the simulation has reached ``t``). Both are checked; this is what lets
the channel discard superseded copies at publish time.

Because a published time moves every receiver's clock, the channel has a time window: a
message stamped more than ``max_lead_s`` seconds after the channel's time (the latest message
time or receiver query since :meth:`Channel.reset`, and at least reset's ``start_time``) is
outside it. It is rejected at publish with :class:`OutOfWindowError` (or, with
``out_of_window="drop"``, dropped and counted in :attr:`Channel.dropped`), and nothing else
changes, so one message stamped ``1e300`` cannot make every receiver fail until the next reset.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Iterable

from forl_ma.channels.delivery import DeliveryStage, as_stages
from forl_ma.channels.message import Forecast

__all__ = ["Channel", "OutOfWindowError", "UnknownParticipantError"]

#: default ``max_lead_s``: one day of simulation time [s]
DEFAULT_MAX_LEAD_S = 86400.0
OUT_OF_WINDOW = ("raise", "drop")

# Tolerance [s] for comparing simulation times (float rounding of sums like 30.1 + 0.2).
_EPS = 1e-9


class UnknownParticipantError(LookupError):
    """A sender or receiver id the channel does not know (or a receiver not subscribed to a sender)."""


class OutOfWindowError(ValueError):
    """A published message stamped too far after the channel's time (see ``max_lead_s``)."""


class _Inbox:
    __slots__ = ("senders", "in_flight", "latest", "last_now")

    def __init__(self, senders: frozenset[str] | None):
        self.senders = senders  # None: every sender
        self.in_flight: list[tuple[float, int, Forecast]] = []  # heap of (arrival, seq, message)
        self.latest: dict[str, Forecast] = {}
        self.last_now = -math.inf

    def accepts(self, sender: str) -> bool:
        return self.senders is None or sender in self.senders

    def advance(self, now: float) -> None:
        heap, latest = self.in_flight, self.latest
        while heap and heap[0][0] <= now + _EPS:
            _, _, msg = heapq.heappop(heap)
            old = latest.get(msg.sender)
            if old is None or msg.time >= old.time:
                latest[msg.sender] = msg


class Channel:
    """Publish/subscribe channel for :class:`~forl_ma.channels.message.Forecast` messages.

    Args:
        delivery: a delivery stage, a sequence of stages applied in order, or None for perfect
            delivery (no latency, no loss, whole horizon).
        senders: optional ids of the senders allowed on this channel. When given, publishing
            from or subscribing to any other id raises :class:`UnknownParticipantError` (more
            can be declared with :meth:`add_sender`). When None, any sender may publish.
        max_lead_s: how far [s] a message's time may lie after the channel's time (> 0;
            ``math.inf`` for no window). Default one day.
        out_of_window: ``"raise"`` (:class:`OutOfWindowError` at publish) or ``"drop"`` (the
            message is dropped and counted in :attr:`dropped`).

    Raises:
        ValueError: for a non-positive or NaN ``max_lead_s`` or an unknown ``out_of_window``.

    Example::

        ch = Channel([Latency(1.0), Loss(0.1, seed=0)], senders=["tls0"])
        ch.subscribe("fleet", senders=["tls0"])
        ch.publish(Forecast("tls0", time=30.0, step_length=3.0, actions=[2, 2, 0]))
        ch.latest("fleet", "tls0", now=30.0)   # None: still in flight
        ch.latest("fleet", "tls0", now=31.0)   # the forecast (unless lost)
    """

    def __init__(
        self,
        delivery: DeliveryStage | Iterable[DeliveryStage] | None = None,
        *,
        senders: Iterable[str] | None = None,
        max_lead_s: float = DEFAULT_MAX_LEAD_S,
        out_of_window: str = "raise",
    ):
        max_lead_s = float(max_lead_s)
        if not max_lead_s > 0:
            raise ValueError(f"max_lead_s must be > 0 seconds (math.inf for no window), got {max_lead_s!r}")
        if out_of_window not in OUT_OF_WINDOW:
            raise ValueError(f"out_of_window must be one of {OUT_OF_WINDOW}, got {out_of_window!r}")
        self.max_lead_s = max_lead_s
        self.out_of_window = out_of_window
        #: messages dropped since the last reset because they lay outside the time window
        self.dropped = 0
        self._start = 0.0  # reset's start_time [s]
        self._queried = -math.inf  # latest ``now`` any receiver asked with since the last reset
        self.stages: tuple[DeliveryStage, ...] = as_stages(delivery)
        self._senders: set[str] | None = None if senders is None else set()
        for s in senders or ():
            self.add_sender(s)
        self._inboxes: dict[str, _Inbox] = {}
        self._clock = -math.inf  # largest message.time published since the last reset
        self._seq = 0

    # ------------------------------------------------------------ participants
    @property
    def senders(self) -> frozenset[str] | None:
        """Declared sender ids, or None when any sender may publish."""
        return None if self._senders is None else frozenset(self._senders)

    @property
    def receivers(self) -> tuple[str, ...]:
        """Subscribed receiver ids in subscription order."""
        return tuple(self._inboxes)

    def add_sender(self, sender: str) -> None:
        """Declare a sender id (only meaningful for a channel built with ``senders=``)."""
        if not isinstance(sender, str) or not sender:
            raise ValueError(f"sender id must be a non-empty string, got {sender!r}")
        if self._senders is None:
            self._senders = set()
        self._senders.add(sender)

    def _check_sender(self, sender: str) -> None:
        if self._senders is not None and sender not in self._senders:
            raise UnknownParticipantError(f"unknown sender {sender!r}; declared senders: {sorted(self._senders)}")

    def subscribe(self, receiver: str, senders: Iterable[str] | None = None) -> None:
        """Register ``receiver`` for messages from ``senders`` (None: from every sender).

        A receiver gets copies of messages published from now on (not earlier ones).
        Subscribing an id twice raises ``ValueError``; call :meth:`unsubscribe` first.
        """
        if not isinstance(receiver, str) or not receiver:
            raise ValueError(f"receiver id must be a non-empty string, got {receiver!r}")
        if receiver in self._inboxes:
            raise ValueError(f"receiver {receiver!r} is already subscribed")
        chosen = None
        if senders is not None:
            if isinstance(senders, str):
                senders = [senders]
            chosen = frozenset(senders)
            for s in chosen:
                self._check_sender(s)
        self._inboxes[receiver] = _Inbox(chosen)

    def unsubscribe(self, receiver: str) -> None:
        """Forget ``receiver`` and everything delivered to it."""
        self._inbox(receiver)
        del self._inboxes[receiver]

    def _inbox(self, receiver: str) -> _Inbox:
        try:
            return self._inboxes[receiver]
        except KeyError:
            raise UnknownParticipantError(
                f"unknown receiver {receiver!r}; subscribed receivers: {list(self._inboxes)}"
            ) from None

    # ---------------------------------------------------------------- traffic
    def publish(self, message: Forecast) -> int:
        """Send ``message`` to every receiver subscribed to its sender.

        Returns:
            the number of copies put in flight (after losses); 0 for a message dropped as
            outside the time window (``out_of_window="drop"``).
        Raises:
            TypeError: for anything that is not a :class:`Forecast`.
            UnknownParticipantError: for an undeclared sender.
            OutOfWindowError: for a message stamped more than ``max_lead_s`` after the
                channel's time (``out_of_window="raise"``); the channel is unchanged.
        """
        if not isinstance(message, Forecast):
            raise TypeError(f"Channel.publish expects a Forecast, got {type(message).__name__}")
        self._check_sender(message.sender)
        now = max(self._start, self._clock, self._queried)
        if message.time > now + self.max_lead_s + _EPS:
            if self.out_of_window == "drop":
                self.dropped += 1
                return 0
            raise OutOfWindowError(
                f"Forecast from {message.sender!r} at time {message.time!r} s lies more than "
                f"max_lead_s={self.max_lead_s:g} s after the channel's time {now:g} s; "
                "stamp messages with the simulation time of the decision"
            )
        if message.time > self._clock:
            self._clock = message.time
        queued = 0
        for receiver, inbox in self._inboxes.items():
            if not inbox.accepts(message.sender):
                continue
            copy, arrival = message, message.time
            for stage in self.stages:
                out = stage.apply(copy, receiver, arrival)
                if out is None:
                    break
                copy, arrival = self._check_stage_output(stage, message, out)
            else:
                heapq.heappush(inbox.in_flight, (arrival, self._seq, copy))
                self._seq += 1
                queued += 1
            # Time is at least self._clock now: whatever arrives by then is settled.
            inbox.advance(self._clock)
        return queued

    @staticmethod
    def _check_stage_output(stage, message: Forecast, out) -> tuple[Forecast, float]:
        try:
            copy, arrival = out
            arrival = float(arrival)
        except (TypeError, ValueError):
            raise TypeError(f"delivery stage {stage!r} must return (Forecast, arrival) or None, got {out!r}") from None
        if not isinstance(copy, Forecast) or copy.sender != message.sender:
            raise TypeError(f"delivery stage {stage!r} returned {copy!r}, not a Forecast from {message.sender!r}")
        if not math.isfinite(arrival) or arrival < message.time - _EPS:
            raise ValueError(
                f"delivery stage {stage!r} gave arrival {arrival} before the message's time {message.time}"
            )
        return copy, arrival

    def _advance(self, receiver: str, now: float) -> _Inbox:
        inbox = self._inbox(receiver)
        now = float(now)
        if not math.isfinite(now):
            raise ValueError(f"now must be a finite simulation time [s], got {now!r}")
        if now < inbox.last_now - _EPS:
            raise ValueError(
                f"receiver {receiver!r} asked at now={now} after now={inbox.last_now}: "
                "simulation time must not go backwards (call reset() between episodes)"
            )
        if now < self._clock - _EPS:
            raise ValueError(
                f"now={now} is earlier than a published message's time {self._clock}: "
                "a message can only be published once the simulation has reached its time"
            )
        inbox.last_now = max(inbox.last_now, now)
        self._queried = max(self._queried, now)
        inbox.advance(now)
        return inbox

    def deliveries(self, receiver: str, now: float) -> dict[str, Forecast]:
        """Newest arrived message per sender for ``receiver`` at simulation time ``now`` [s].

        A new dict ``{sender: Forecast}``; senders with nothing arrived yet are absent. A
        message may be stale (``not message.covers(now)``): the channel keeps it, the receiver
        decides (the SPaT conversion then yields an empty timeline).
        """
        return dict(self._advance(receiver, now).latest)

    def latest(self, receiver: str, sender: str, now: float) -> Forecast | None:
        """Newest message from ``sender`` arrived at ``receiver`` by ``now`` [s], or None.

        Raises :class:`UnknownParticipantError` when ``receiver`` is not subscribed to
        ``sender`` (or ``sender`` is undeclared on a channel with declared senders).
        """
        self._check_sender(sender)
        inbox = self._advance(receiver, now)
        if not inbox.accepts(sender):
            raise UnknownParticipantError(f"receiver {receiver!r} is not subscribed to sender {sender!r}")
        return inbox.latest.get(sender)

    def in_flight(self, receiver: str) -> int:
        """Number of copies on their way to ``receiver`` (for monitoring memory use)."""
        return len(self._inbox(receiver).in_flight)

    def reset(self, seed: int | None = None, *, clear_subscriptions: bool = False, start_time: float = 0.0) -> None:
        """Start a new episode: drop every message (delivered or in flight) and restart the
        clock. Stage i is reset with ``seed + i`` (distinct streams per stage) or None; a
        :class:`~forl_ma.channels.delivery.Loss` re-seeds only when a seed is given.
        Subscriptions are kept unless ``clear_subscriptions``.

        Args:
            seed: base seed of the delivery stages, or None.
            clear_subscriptions: forget every receiver too.
            start_time: the episode's first simulation time [s] (e.g. SUMO's ``--begin``):
                the time window starts there (see ``max_lead_s``).
        Raises:
            ValueError: for a non-finite ``start_time``.
        """
        start_time = float(start_time)
        if not math.isfinite(start_time):
            raise ValueError(f"start_time must be a finite simulation time [s], got {start_time!r}")
        if clear_subscriptions:
            self._inboxes.clear()
        for receiver, inbox in list(self._inboxes.items()):
            self._inboxes[receiver] = _Inbox(inbox.senders)
        self._clock = -math.inf
        self._seq = 0
        self._start = start_time
        self._queried = -math.inf
        self.dropped = 0
        for i, stage in enumerate(self.stages):
            stage.reset(None if seed is None else seed + i)

    def __repr__(self) -> str:
        return f"Channel(stages={list(self.stages)!r}, receivers={list(self._inboxes)!r})"
