"""One traffic light: its green phases, yellow/all-red transitions and controlled lanes.

A :class:`TrafficSignal` is built from the network file (``sumolib``), so everything static
is known before any simulation runs: the green phases and their signal-state strings, the
network's own (fixed-time) program, the links it controls (link index → incoming lane,
outgoing lane), the incoming approaches. Per episode it is *bound* to a running simulation
and then drives the light one simulated second at a time.

Action rule (paper, appendix A.2): the action is the index of the **green phase wanted
next**; the phase-change rule (yellow, all-red, transitions spanning decisions) and the state
characters live in :mod:`forl_ma.envs.tsc.signal_rules`, shared with the SPaT conversion. The
light adds what only a controlled light has: while a transition that started earlier is still
running (only possible when ``yellow_time + all_red_time > delta_t``), or while the current
green has been shown for less than ``min_green`` s, only the current/target green is allowed:
:meth:`TrafficSignal.action_mask` says so and :meth:`TrafficSignal.check_action` rejects
anything else with ``ValueError`` (never a silent rewrite). With the defaults (``delta_t =
yellow_time = 3``, ``all_red_time = min_green = 0``) every action is always allowed.

Times are integer seconds; the signal state is set with ``setRedYellowGreenState`` only when
it changes.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from forl_ma.envs.tsc.signal_rules import (
    GREEN_CHARS,
    PhaseClock,
    is_green_phase,
    program_all_red,
    transition_states,
)


@dataclass(frozen=True)
class ProgramPhase:
    """A phase of a SUMO tls program: signal-state string and durations [s]."""

    state: str
    duration: float
    min_dur: float = -1.0
    max_dur: float = -1.0


@dataclass(frozen=True)
class Link:
    """One controlled link (signal index ``index`` in the state string)."""

    index: int
    in_lane: str
    out_lane: str


class TrafficSignal:
    """Static description and per-episode dynamics of one SUMO traffic light.

    Args:
        tls_id: SUMO tls id (also the agent id).
        program: The network's own program (``ProgramPhase`` list) — the fixed-time plan.
        links: Controlled links ordered by signal index.
        lane_lengths: Length [m] of every incoming lane.
        delta_t, yellow_time, all_red_time, min_green: Decision period and transition timings [s]
            (integers); ``yellow_time=None`` takes the program's longest yellow (3 s if it has
            none), ``all_red_time=None`` its longest all-red (:func:`program_all_red`; 0 if none).
        program_id: The network's program id (for switching back to it).
        program_offset: The program's ``offset`` [s]: SUMO shifts the cycle by it, the program
            being at cycle position ``(t - offset) mod cycle`` at time ``t``.
    """

    def __init__(
        self,
        tls_id: str,
        program: Sequence[ProgramPhase],
        links: Sequence[Link],
        lane_lengths: dict[str, float],
        *,
        delta_t: int = 3,
        yellow_time: int | None = 3,
        all_red_time: int | None = 0,
        min_green: int = 0,
        program_id: str = "0",
        program_offset: float = 0.0,
    ) -> None:
        self.id = tls_id
        self.program_id = program_id
        self.program_offset = float(program_offset)
        self.fixed_program: tuple[ProgramPhase, ...] = tuple(program)
        if not self.fixed_program:
            raise ValueError(f"traffic light {tls_id!r} has an empty program")
        greens: list[str] = []
        self.green_durations: list[float] = []
        for ph in self.fixed_program:
            if is_green_phase(ph.state) and ph.state not in greens:
                greens.append(ph.state)
                self.green_durations.append(float(ph.duration))
        if not greens:
            raise ValueError(f"traffic light {tls_id!r}: its program has no green phase")
        #: Signal-state strings of the green phases; action ``a`` selects ``green_phases[a]``.
        self.green_phases: tuple[str, ...] = tuple(greens)
        #: For every phase of ``fixed_program``: the green index it shows or leads to.
        self.program_green_index: tuple[int, ...] = self._program_green_index()
        if yellow_time is None:  # take the network's own yellow duration
            ys = [p.duration for p in self.fixed_program if "y" in p.state.lower()]
            yellow_time = int(round(max(ys))) if ys else 3
        if all_red_time is None:  # take the network's own all-red (clearance) duration
            all_red_time = int(round(program_all_red([(p.state, p.duration) for p in self.fixed_program])))
        for name, v in (
            ("delta_t", delta_t),
            ("yellow_time", yellow_time),
            ("all_red_time", all_red_time),
            ("min_green", min_green),
        ):
            if int(v) != v or v < 0:
                raise ValueError(f"{name} must be a non-negative integer number of seconds, got {v!r}")
        if delta_t < 1:
            raise ValueError(f"delta_t must be >= 1 s, got {delta_t}")
        self.delta_t = int(delta_t)
        self.yellow_time = int(yellow_time)
        self.all_red_time = int(all_red_time)
        self.min_green = int(min_green)
        self.links: tuple[Link, ...] = tuple(sorted(links, key=lambda lk: lk.index))
        n_links = len(self.green_phases[0])
        #: incoming lane of every link index (``None`` for unused indices) — for SPaT per lane.
        self.link_lanes: list[str | None] = [None] * n_links
        for lk in self.links:
            if lk.index < n_links:
                self.link_lanes[lk.index] = lk.in_lane
        self.incoming_lanes: tuple[str, ...] = tuple(dict.fromkeys(lk.in_lane for lk in self.links))
        self.outgoing_lanes: tuple[str, ...] = tuple(dict.fromkeys(lk.out_lane for lk in self.links))
        self.lane_lengths = {ln: float(lane_lengths[ln]) for ln in self.incoming_lanes}
        #: Incoming edges (approaches) → their incoming lanes, in first-seen order.
        self.approaches: dict[str, tuple[str, ...]] = {}
        for ln in self.incoming_lanes:
            edge = ln.rsplit("_", 1)[0]
            self.approaches[edge] = self.approaches.get(edge, ()) + (ln,)
        # (in-lane index, out-lane index) pairs that are green in each phase (max-pressure).
        in_idx = {ln: i for i, ln in enumerate(self.incoming_lanes)}
        out_idx = {ln: i for i, ln in enumerate(self.outgoing_lanes)}
        self.phase_movements: tuple[tuple[tuple[int, int], ...], ...] = tuple(
            tuple(
                sorted({(in_idx[lk.in_lane], out_idx[lk.out_lane]) for lk in self.links if g[lk.index] in GREEN_CHARS})
            )
            for g in self.green_phases
        )
        #: incoming-lane indices with a green link in each phase.
        self.phase_lanes: tuple[tuple[int, ...], ...] = tuple(
            tuple(sorted({i for i, _ in mv})) for mv in self.phase_movements
        )
        #: incoming-lane indices with a *protected* (``G``) link in each phase (greedy queue).
        self.phase_priority_lanes: tuple[tuple[int, ...], ...] = tuple(
            tuple(sorted({in_idx[lk.in_lane] for lk in self.links if g[lk.index] == "G"})) for g in self.green_phases
        )
        self._conn = None
        self._reset_state(0.0)

    # ------------------------------------------------------------ static helpers
    @functools.cached_property
    def n_green(self) -> int:
        """Number of green phases = size of the action space."""
        return len(self.green_phases)

    def _program_green_index(self) -> tuple[int, ...]:
        n = len(self.fixed_program)
        out = []
        for i in range(n):
            for k in range(n):
                st = self.fixed_program[(i + k) % n].state
                if is_green_phase(st):
                    out.append(self.green_phases.index(st))
                    break
        return tuple(out)

    def transition(self, current: int, target: int) -> list[tuple[str, int]]:
        """Signal states and durations [s] shown between green ``current`` and ``target``
        (:func:`~forl_ma.envs.tsc.signal_rules.transition_states`)."""
        return transition_states(
            self.green_phases[current], self.green_phases[target], self.yellow_time, self.all_red_time
        )

    def fixed_time_green(self, sim_time: float) -> int:
        """Green index the network's own program shows (or switches to next) during the second
        starting at ``sim_time`` [s], its ``offset`` honoured as SUMO does (cycle position
        ``(sim_time - offset) mod cycle``, whatever the simulation's begin time)."""
        cycle = sum(p.duration for p in self.fixed_program)
        t = (sim_time - self.program_offset) % cycle if cycle > 0 else 0.0
        for i, p in enumerate(self.fixed_program):
            if t < p.duration:
                return self.program_green_index[i]
            t -= p.duration
        return self.program_green_index[-1]

    # ------------------------------------------------------------ dynamics
    def _reset_state(self, now: float) -> None:
        #: the phase-change state (green in force, transition still to show)
        self.clock = PhaseClock(self.green_phases, self.yellow_time, self.all_red_time, green=0)
        self.green_since = float(now)  #: sim time [s] at which ``green`` is (or will be) shown
        self._shown: str | None = None
        self.external: str | None = None  # "static"/"actuated": SUMO runs the light

    @property
    def green(self) -> int:
        """Index of the green shown now, or the target of a running transition."""
        return self.clock.green

    def bind(self, conn, now: float, external: str | None = None, program_id: str | None = None) -> None:
        """Attach to a running simulation at time ``now`` [s] and show green 0.

        ``external`` = ``"static"``/``"actuated"`` hands the light to SUMO's program
        ``program_id`` instead (see :class:`forl_ma.envs.tsc.controllers.ActuatedController`).
        """
        self._conn = conn
        self._reset_state(now)
        self.external = external
        if external is None:
            self._show(self.green_phases[0])
        else:
            conn.trafficlight.setProgram(self.id, program_id or self.program_id)
            self.sync_external(now)

    @property
    def can_mask(self) -> bool:
        """Whether :meth:`action_mask` can ever forbid an action under these timings."""
        return self.min_green > 0 or self.yellow_time + self.all_red_time > self.delta_t

    @property
    def in_transition(self) -> bool:
        """Whether a yellow/all-red transition is running (or starts now)."""
        return bool(self.clock.pending)

    def time_in_green(self, now: float) -> float:
        """Seconds the current green has been shown (0 during a transition)."""
        return max(0.0, float(now) - self.green_since)

    def _locked(self, now: float) -> bool:
        """Whether only the current/target green is allowed at ``now`` (the mask's rule)."""
        return self.external is None and bool(self.clock.pending or self.time_in_green(now) < self.min_green)

    def action_mask(self, now: float) -> np.ndarray:
        """``int8`` array of shape ``(n_green,)``: 1 where the action is allowed at ``now``
        (a new array each call)."""
        if self._locked(now):
            mask = np.zeros(self.n_green, dtype=np.int8)
            mask[self.clock.green] = 1
            return mask
        return self._all_allowed.copy()

    @functools.cached_property
    def _all_allowed(self) -> np.ndarray:
        return np.ones(self.n_green, dtype=np.int8)

    def check_action(self, action: int, now: float) -> None:
        """Raise if the decision ``action`` (an ``int``) may not be taken at ``now`` [s].

        Raises:
            ValueError: ``action`` outside ``0..n_green-1``, or forbidden by
                :meth:`action_mask` (a transition is running, or min green not reached).
        """
        if not 0 <= action < self.n_green:
            raise ValueError(f"signal {self.id!r}: action {action!r} outside Discrete({self.n_green})")
        if action != self.clock.green and self._locked(now):
            why = (
                "a transition is running"
                if self.clock.pending
                else (f"green {self.green} shown {self.time_in_green(now):g} s < min_green {self.min_green} s")
            )
            raise ValueError(
                f"signal {self.id!r}: action {action} not allowed at t={now:g} s ({why}); see info['action_mask']"
            )

    def apply_action(self, action: int, now: float) -> bool:
        """Apply a decision already accepted by :meth:`check_action`; returns whether a
        transition started. With the light under SUMO's control nothing is applied."""
        if self.external is not None or action == self.clock.green:
            return False
        self.green_since = float(now) + self.clock.decide(action)
        return True

    def set_action(self, action: int, now: float) -> bool:
        """Check and apply the decision taken at ``now`` [s]; returns whether a transition
        started (see :meth:`check_action` for what raises)."""
        a = int(action)
        self.check_action(a, now)
        return self.apply_action(a, now)

    @property
    def changes_state(self) -> bool:
        """Whether :meth:`tick` can set a new state before the next decision: a transition is
        running, or the green it leads to is not shown yet (never under SUMO's control)."""
        return self.external is None and bool(self.clock.pending or self._shown != self.green_phases[self.clock.green])

    def tick(self) -> None:
        """Set the state for the coming simulated second (call before each SUMO step)."""
        if self.external is not None:
            return
        state = self.clock.tick()
        if state != self._shown:
            self._show(state)

    def _show(self, state: str) -> None:
        self._conn.trafficlight.setRedYellowGreenState(self.id, state)
        self._shown = state

    def sync_external(self, now: float) -> None:
        """Under SUMO's control: read which green is shown / next, to report it."""
        idx = int(self._conn.trafficlight.getPhase(self.id))
        state = self._conn.trafficlight.getRedYellowGreenState(self.id)
        green = self.program_green_index[idx % len(self.program_green_index)]
        transition = not is_green_phase(state)
        if green != self.clock.green or (transition and not self.clock.pending):
            self.green_since = float(now) + (1.0 if transition else 0.0)
        self.clock.green = green
        self.clock.pending = [[state, 1]] if transition else []
        self._shown = state

    @property
    def state(self) -> str | None:
        """Signal-state string currently shown (``None`` before binding)."""
        return self._shown

    def __repr__(self) -> str:
        return (
            f"TrafficSignal({self.id!r}, greens={self.n_green}, lanes={len(self.incoming_lanes)}, "
            f"yellow={self.yellow_time}s, all_red={self.all_red_time}s)"
        )
