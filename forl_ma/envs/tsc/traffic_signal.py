"""One traffic light: its green phases, yellow/all-red transitions and controlled lanes.

A :class:`TrafficSignal` is built from the network file (``sumolib``), so everything static
is known before any simulation runs: the green phases and their signal-state strings, the
network's own (fixed-time) program, the links it controls (link index → incoming lane,
outgoing lane), the incoming approaches. Per episode it is *bound* to a running simulation
and then drives the light one simulated second at a time.

Action rule (paper, appendix A.2):
the action is the index of the **green phase wanted next**. At a decision instant

- same green as now → the green continues;
- another green → ``yellow_time`` s of yellow (links green now and red in the target turn
  ``y``), then ``all_red_time`` s of all-red (links not green in both turn ``r``), then the
  new green. The transition is real signal time, visible in the observation
  (``in_transition`` flag, time-in-green = 0);
- while a transition that started earlier is still running (only possible when
  ``yellow_time + all_red_time > delta_t``), or while the current green has been shown for
  less than ``min_green`` s, only the current/target green is allowed: :meth:`action_mask`
  says so and :meth:`set_action` rejects anything else with ``ValueError`` (never a silent
  rewrite). With the defaults (``delta_t = yellow_time = 3``, ``all_red_time = min_green = 0``)
  every action is always allowed.

Times are integer seconds; the signal state is set with ``setRedYellowGreenState`` only when
it changes.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

GREEN_CHARS = frozenset("Gg")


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


def is_green_phase(state: str) -> bool:
    """A green phase has at least one green link and no yellow."""
    return any(c in GREEN_CHARS for c in state) and "y" not in state.lower()


def yellow_state(current: str, target: str) -> str:
    """Yellow between two greens: links green in ``current`` but not in ``target`` → ``y``."""
    return "".join(
        "y" if (a in GREEN_CHARS and b not in GREEN_CHARS) else a for a, b in zip(current, target)
    )


def all_red_state(current: str, target: str) -> str:
    """All-red between two greens: every link not green in both → ``r``."""
    return "".join(
        a if (a in GREEN_CHARS and b in GREEN_CHARS) else "r" for a, b in zip(current, target)
    )


class TrafficSignal:
    """Static description and per-episode dynamics of one SUMO traffic light.

    Parameters
    ----------
    tls_id:
        SUMO tls id (also the agent id).
    program:
        The network's own program (``ProgramPhase`` list) — the fixed-time plan.
    links:
        Controlled links ordered by signal index.
    lane_lengths:
        Length [m] of every incoming lane.
    delta_t, yellow_time, all_red_time, min_green:
        Decision period and transition timings [s] (integers).
    program_id:
        The network's program id (for switching back to it).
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
        all_red_time: int = 0,
        min_green: int = 0,
        program_id: str = "0",
    ) -> None:
        self.id = tls_id
        self.program_id = program_id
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
        for name, v in (("delta_t", delta_t), ("yellow_time", yellow_time),
                        ("all_red_time", all_red_time), ("min_green", min_green)):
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
            tuple(sorted({(in_idx[lk.in_lane], out_idx[lk.out_lane])
                          for lk in self.links if g[lk.index] in GREEN_CHARS}))
            for g in self.green_phases
        )
        #: incoming-lane indices with a green link in each phase.
        self.phase_lanes: tuple[tuple[int, ...], ...] = tuple(
            tuple(sorted({i for i, _ in mv})) for mv in self.phase_movements
        )
        #: incoming-lane indices with a *protected* (``G``) link in each phase (greedy queue).
        self.phase_priority_lanes: tuple[tuple[int, ...], ...] = tuple(
            tuple(sorted({in_idx[lk.in_lane] for lk in self.links if g[lk.index] == "G"}))
            for g in self.green_phases
        )
        self._conn = None
        self._reset_state(0.0)

    # ------------------------------------------------------------ static helpers
    @property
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
        """Signal states and durations [s] shown between green ``current`` and ``target``."""
        if current == target:
            return []
        a, b = self.green_phases[current], self.green_phases[target]
        seq = []
        if self.yellow_time:
            seq.append((yellow_state(a, b), self.yellow_time))
        if self.all_red_time:
            seq.append((all_red_state(a, b), self.all_red_time))
        return seq

    def fixed_time_green(self, sim_time: float) -> int:
        """Green index the network's own program shows (or switches to next) at ``sim_time`` [s]."""
        cycle = sum(p.duration for p in self.fixed_program)
        t = sim_time % cycle if cycle > 0 else 0.0
        for i, p in enumerate(self.fixed_program):
            if t < p.duration:
                return self.program_green_index[i]
            t -= p.duration
        return self.program_green_index[-1]

    # ------------------------------------------------------------ dynamics
    def _reset_state(self, now: float) -> None:
        self.green = 0  #: index of the green shown now, or the target of a running transition
        self.green_since = float(now)  #: sim time [s] at which ``green`` is (or will be) shown
        self._pending: list[list] = []  # [state, seconds left]
        self._shown: str | None = None
        self.external: str | None = None  # "static"/"actuated": SUMO runs the light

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
        return bool(self._pending)

    def time_in_green(self, now: float) -> float:
        """Seconds the current green has been shown (0 during a transition)."""
        return max(0.0, float(now) - self.green_since)

    def action_mask(self, now: float) -> np.ndarray:
        """``int8`` array of shape ``(n_green,)``: 1 where the action is allowed at ``now``."""
        if self.external is None and (self._pending or self.time_in_green(now) < self.min_green):
            mask = np.zeros(self.n_green, dtype=np.int8)
            mask[self.green] = 1
            return mask
        return np.ones(self.n_green, dtype=np.int8)

    def set_action(self, action: int, now: float) -> bool:
        """Apply the decision taken at ``now`` [s]; returns whether a transition started.

        Raises ``ValueError`` for an action outside ``0..n_green-1`` or not allowed by
        :meth:`action_mask`. With the light under SUMO's control the action is not applied.
        """
        a = int(action)
        if not 0 <= a < self.n_green:
            raise ValueError(f"signal {self.id!r}: action {action!r} outside Discrete({self.n_green})")
        if self.external is not None or a == self.green:
            return False
        if self._pending or self.time_in_green(now) < self.min_green:  # == not action_mask(now)[a]
            why = "a transition is running" if self._pending else (
                f"green {self.green} shown {self.time_in_green(now):g} s < min_green {self.min_green} s")
            raise ValueError(f"signal {self.id!r}: action {a} not allowed at t={now:g} s ({why}); see info['action_mask']")
        seq = self.transition(self.green, a)
        self._pending = [[s, d] for s, d in seq]
        self.green = a
        self.green_since = float(now) + sum(d for _, d in seq)
        return True

    def tick(self) -> None:
        """Set the state for the coming simulated second (call before each SUMO step)."""
        if self.external is not None:
            return
        if self._pending:
            seg = self._pending[0]
            state = seg[0]
            seg[1] -= 1
            if seg[1] <= 0:
                self._pending.pop(0)
        else:
            state = self.green_phases[self.green]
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
        if green != self.green or (transition and not self._pending):
            self.green_since = float(now) + (1.0 if transition else 0.0)
        self.green = green
        self._pending = [[state, 1]] if transition else []
        self._shown = state

    @property
    def state(self) -> str | None:
        """Signal-state string currently shown (``None`` before binding)."""
        return self._shown

    def timeline(self, actions: Sequence[int]) -> list[str]:
        """Per-second signal states if the decisions ``actions`` are taken from now on.

        One state string per simulated second for ``len(actions) * delta_t`` seconds,
        starting at the next decision instant (the SPaT a phase forecast implies; the
        channel engineer converts it per link with :attr:`link_lanes`). Does not change
        the signal.
        """
        pending = [list(p) for p in self._pending]
        green = self.green
        out: list[str] = []
        for a in actions:
            a = int(a)
            if not 0 <= a < self.n_green:
                raise ValueError(f"signal {self.id!r}: action {a} outside Discrete({self.n_green})")
            if a != green and not pending:
                pending = [[s, d] for s, d in self.transition(green, a)]
                green = a
            for _ in range(self.delta_t):
                if pending:
                    out.append(pending[0][0])
                    pending[0][1] -= 1
                    if pending[0][1] <= 0:
                        pending.pop(0)
                else:
                    out.append(self.green_phases[green])
        return out

    def __repr__(self) -> str:
        return (f"TrafficSignal({self.id!r}, greens={self.n_green}, lanes={len(self.incoming_lanes)}, "
                f"yellow={self.yellow_time}s, all_red={self.all_red_time}s)")
