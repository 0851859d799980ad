"""SUMO signal states and the phase-change rule: the one home of both (paper appendix A.2).

Used by the traffic env's :class:`~forl_ma.envs.tsc.traffic_signal.TrafficSignal` (what SUMO
is told to show) and by the SPaT conversion :mod:`forl_ma.glosa.spat` (what a receiver reads from
a phase forecast); a test
runs the env on real SUMO and checks its light states second by second against
:func:`replay_states`.

State characters (one per link index, SUMO's
https://sumo.dlr.de/docs/Simulation/Traffic_Lights.html#signal_state_definitions):

=====  ==========================================  =========  ==========
char   SUMO meaning                                green?     passable?
=====  ==========================================  =========  ==========
``G``  green, priority                             yes        yes
``g``  green, no priority (yield)                  yes        yes
``O``  off, no signal (vehicles have priority)     no         yes
``o``  off, blinking (vehicles yield)              no         yes
``y``  yellow (amber)                              no         no
``u``  red-yellow (about to turn green)            no         no
``r``  red                                         no         no
``s``  green right-turn arrow: stop, then go       no         no
=====  ==========================================  =========  ==========

*Green* (:data:`GREEN_CHARS` = ``G``, ``g``) is SUMO's own notion: a phase is a green phase
when it shows ``G``/``g`` and no yellow (SUMO's ``MSPhaseDefinition::isGreenPhase``), and only
a link that *was showing green* gets a yellow when it loses it. ``O``/``o`` mean the light is
switched off for that link: no signal is shown, so there is nothing to turn yellow, and the
link is not part of any phase's green. *Passable* (:data:`PASSABLE_CHARS`) is what a SPaT
receiver needs: may a vehicle cross without stopping? That holds for green and for "off"
links (right of way or yield, as at an unsignalised junction), not for ``s`` (stop first).

Phase-change rule: every decision step a light chooses one of its green phases (the action
is the index into its greens). The green in force kept → it continues. Another green →
``yellow`` s of :func:`yellow_state` (links green now and not in the target turn ``y``, every
other link keeps its character), then ``all_red`` s of :func:`all_red_state` (links green in
both keep their character, all others ``r``), then the new green. The transition is signal
time: when ``yellow + all_red`` exceeds the decision step it runs on into the next step(s);
a decision taken while a transition runs can only be its target (the env masks anything else)
and is read as such. :class:`PhaseClock` holds that state; :func:`replay_states` replays a
decision sequence into per-second states.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence

__all__ = [
    "GREEN_CHARS",
    "OFF_CHARS",
    "PASSABLE_CHARS",
    "STOP_CHARS",
    "SIGNAL_CHARS",
    "PhaseClock",
    "Segment",
    "all_red_state",
    "check_state",
    "is_green_phase",
    "passable_flags",
    "program_all_red",
    "replay_segments",
    "replay_states",
    "states_per_second",
    "transition_states",
    "yellow_state",
]

#: SUMO's green: a link showing ``G`` (priority) or ``g`` (yield) has a green signal.
GREEN_CHARS = frozenset("Gg")
#: The light is off for the link: ``O`` no signal (priority), ``o`` blinking (yield).
OFF_CHARS = frozenset("Oo")
#: A vehicle may cross without stopping: green or off.
PASSABLE_CHARS = GREEN_CHARS | OFF_CHARS
#: A vehicle must stop (or is about to have to): red, yellow, red-yellow, stop-then-go arrow.
STOP_CHARS = frozenset("rysu")
#: Every character a state string may hold.
SIGNAL_CHARS = PASSABLE_CHARS | STOP_CHARS

_EPS = 1e-9


@functools.lru_cache(maxsize=4096)
def check_state(state: str) -> str:
    """Return ``state`` if it is a non-empty SUMO state string of known characters.

    Raises:
        ValueError: naming the unknown characters (or the non-string / empty value).
    """
    if not isinstance(state, str) or not state:
        raise ValueError(f"signal state must be a non-empty string, got {state!r}")
    bad = set(state) - SIGNAL_CHARS
    if bad:
        raise ValueError(
            f"signal state {state!r} has unknown characters {sorted(bad)}; "
            "allowed: G g (green), O o (off), r y u s (stop)"
        )
    return state


@functools.lru_cache(maxsize=4096)
def passable_flags(state: str) -> tuple[int, ...]:
    """1 per link a vehicle may cross without stopping (:data:`PASSABLE_CHARS`), else 0."""
    check_state(state)
    return tuple(int(c in PASSABLE_CHARS) for c in state)


def is_green_phase(state: str) -> bool:
    """A green phase shows at least one green link (``G``/``g``) and no yellow."""
    return any(c in GREEN_CHARS for c in state) and "y" not in state.lower()


def program_all_red(phases: Sequence[tuple[str, float]]) -> float:
    """The longest all-red (clearance) time [s] of a network program; 0.0 if it has none.

    A clearance is a run of consecutive phases that are neither green nor yellow (``r``, and
    ``u`` red-yellow before a green), directly after a yellow phase and directly before a green
    phase (the program read cyclically); its time is the run's total duration. Red phases that
    do not lead from a yellow to a green (a ramp meter's long red) are no clearance.

    Args:
        phases: the program's ``(state, duration [s])`` in order.
    """
    n = len(phases)
    longest = 0.0
    for i in range(n):
        if "y" not in phases[i][0].lower():
            continue
        total, k = 0.0, (i + 1) % n
        for _ in range(n - 1):
            state, duration = phases[k]
            if is_green_phase(state) or "y" in state.lower():
                break
            total += float(duration)
            k = (k + 1) % n
        if total > 0 and is_green_phase(phases[k][0]):
            longest = max(longest, total)
    return longest


def _check_pair(current: str, target: str) -> None:
    check_state(current), check_state(target)
    if len(current) != len(target):
        raise ValueError(f"states have different lengths: {current!r} ({len(current)}) vs {target!r} ({len(target)})")


def yellow_state(current: str, target: str) -> str:
    """Yellow between two greens: links green in ``current`` but not in ``target`` → ``y``,
    every other link keeps ``current``'s character."""
    _check_pair(current, target)
    return "".join("y" if (a in GREEN_CHARS and b not in GREEN_CHARS) else a for a, b in zip(current, target))


def all_red_state(current: str, target: str) -> str:
    """All-red (clearance) between two greens: links green in both keep ``current``'s
    character, every other link ``r``."""
    _check_pair(current, target)
    return "".join(a if (a in GREEN_CHARS and b in GREEN_CHARS) else "r" for a, b in zip(current, target))


def transition_states(current: str, target: str, yellow: float, all_red: float) -> list[tuple[str, float]]:
    """States and durations [s] shown between green ``current`` and green ``target``.

    Args:
        current, target: the two green state strings (equal length).
        yellow, all_red: durations [s], ≥ 0; a zero duration is left out.

    Returns:
        ``[(yellow_state, yellow), (all_red_state, all_red)]`` without zero-length entries;
        ``[]`` when ``current == target``.
    """
    return list(_transition(current, target, yellow, all_red))


@functools.lru_cache(maxsize=4096)
def _transition(current: str, target: str, yellow: float, all_red: float) -> tuple[tuple[str, float], ...]:
    """:func:`transition_states` as a tuple, cached: a light switches between the same few
    greens all episode, and building the state strings costs more than a SUMO step's share."""
    if current == target:
        return ()
    seq = []
    if yellow > 0:
        seq.append((yellow_state(current, target), yellow))
    if all_red > 0:
        seq.append((all_red_state(current, target), all_red))
    return tuple(seq)


# A segment is (start [s], end [s], state string); segments are contiguous and sorted.
Segment = tuple[float, float, str]


class PhaseClock:
    """Which green is in force and which transition states are still to show.

    Args:
        greens: the light's green state strings; action ``k`` selects ``greens[k]``.
        yellow, all_red: transition durations [s], ≥ 0.
        green: index of the green shown now (or targeted by ``pending``).
        pending: ``[(state, seconds left), ...]`` still to show before ``greens[green]``.

    Attributes:
        green: index of the green shown now, or the target of the running transition.
        pending: ``[[state, seconds left], ...]`` of the running transition (empty if none).
    """

    __slots__ = ("greens", "yellow", "all_red", "green", "pending")

    def __init__(
        self,
        greens: Sequence[str],
        yellow: float,
        all_red: float = 0.0,
        green: int = 0,
        pending: Sequence[tuple[str, float]] = (),
    ) -> None:
        self.greens = tuple(greens)
        self.yellow = yellow
        self.all_red = all_red
        self.green = int(green)
        self.pending: list[list] = [[s, d] for s, d in pending]

    @property
    def in_transition(self) -> bool:
        """Whether a yellow/all-red transition is running."""
        return bool(self.pending)

    def decide(self, action: int) -> float:
        """Take the decision ``action`` (a green index) now.

        Another green with no transition running starts one; the same green, or any action
        while a transition runs (read as its target), changes nothing.

        Returns:
            The length [s] of the transition started (0.0 if none was started).
        """
        if action == self.green or self.pending:
            return 0.0
        seq = transition_states(self.greens[self.green], self.greens[action], self.yellow, self.all_red)
        self.pending = [[s, d] for s, d in seq]
        self.green = int(action)
        return float(sum(d for _, d in seq))

    def tick(self) -> str:
        """The state shown during the next simulated second (and advance the clock by 1 s)."""
        pending = self.pending
        if pending:
            seg = pending[0]
            seg[1] -= 1
            if seg[1] <= 0:
                pending.pop(0)
            return seg[0]
        return self.greens[self.green]

    def advance(self, start: float, seconds: float) -> list[Segment]:
        """The states shown over ``[start, start + seconds)`` (advancing the clock)."""
        t, end = start, start + seconds
        out: list[Segment] = []
        pending = self.pending
        while pending and end - t > _EPS:
            dur = min(pending[0][1], end - t)
            out.append((t, t + dur, pending[0][0]))
            t += dur
            pending[0][1] -= dur
            if pending[0][1] <= _EPS:
                pending.pop(0)
        if end - t > _EPS:
            out.append((t, end, self.greens[self.green]))
        return out


def replay_segments(clock: PhaseClock, actions: Sequence[int], start: float, step: float) -> list[Segment]:
    """Replay decisions into state segments (advancing ``clock``).

    Args:
        clock: the light's state before the first decision.
        actions: green indices, one per decision step, the first taken at ``start`` [s].
        start: time [s] of the first decision.
        step: decision step [s], > 0.

    Returns:
        Contiguous segments from ``start`` to ``start + len(actions) * step``, neighbours with
        equal states merged.
    """
    segs: list[Segment] = []
    for k, a in enumerate(actions):
        clock.decide(int(a))
        for seg in clock.advance(start + k * step, step):
            if segs and segs[-1][2] == seg[2] and abs(segs[-1][1] - seg[0]) <= _EPS:
                segs[-1] = (segs[-1][0], seg[1], seg[2])
            else:
                segs.append(seg)
    return segs


def states_per_second(segments: Sequence[Segment], start: float, seconds: int) -> list[str]:
    """The state of each second ``[start + i, start + i + 1)`` (read at its middle)."""
    out = []
    for i in range(seconds):
        t = start + i + 0.5
        out.append(next(s for a, b, s in segments if a <= t < b))
    return out


def replay_states(
    greens: Sequence[str], actions: Sequence[int], *, step: int, yellow: int, all_red: int = 0, green: int = 0
) -> list[str]:
    """Per-second states a light shows when deciding ``actions`` every ``step`` s.

    Args:
        greens: green state strings; action ``k`` selects ``greens[k]``.
        actions: one green index per decision, the first at second 0.
        step, yellow, all_red: decision step and transition durations [s].
        green: the green in force before the first decision (no transition running).

    Returns:
        ``len(actions) * step`` state strings, one per simulated second.
    """
    clock = PhaseClock(greens, yellow, all_red, green)
    return states_per_second(replay_segments(clock, actions, 0.0, step), 0.0, len(actions) * step)
