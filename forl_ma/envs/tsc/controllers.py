"""Scripted signal controllers with the learner's action interface.

Each controller is built for one :class:`~forl_ma.envs.tsc.traffic_signal.TrafficSignal`
(``env.signals[agent]``; it uses only the signal's static description, so it is picklable
and works in another process) and returns the green-phase index to choose with
``act(observation, info) -> int``, reading what it needs from ``info`` (the env's
``infos[agent]``). Use it as the policy of that agent:

>>> ctrl = MaxPressureController(env.signals["A0"])
>>> obs, infos = env.reset()
>>> while env.agents:
...     obs, r, term, trunc, infos = env.step({"A0": ctrl.act(obs["A0"], infos["A0"])})

All controllers respect ``info["action_mask"]`` (during a transition they keep the target).

- :class:`FixedTimeController`: the network's own static program, expressed as a phase
  choice every decision: the green the program shows at ``info["sim_time"]`` (during the
  program's yellow/all-red, the green it leads to, so the env's yellow coincides with the
  program's). Green durations are realised to the decision grid (± ``delta_t``). The cycle is
  SUMO's: position ``(t - offset) mod cycle`` at time ``t`` (the program's ``offset``, whatever
  the begin time). With ``delta_t=1`` and the network's yellow and all-red durations
  (``tsc_v0``'s defaults) the light shows SUMO's own program second by second wherever the
  program's transitions are the env's rule (yellow for the links losing green, then all-red),
  after the first change: every light starts an episode on its first green, wherever the
  program is then.
- :class:`ActuatedController`: SUMO's actuated logic runs the light. Build the env with
  ``sumo_programs={agent: "actuated"}`` (``ActuatedController.env_kwargs(agent)``); SUMO then
  switches the light itself and the env does not apply actions for it. ``act`` returns
  ``info["green_phase"]`` — the green SUMO shows (or switches to) — so logged actions are
  the actuated controller's real choices.
- :class:`MaxPressureController`: green phase maximising Σ over its green movements of
  (vehicles on the incoming lane − vehicles on the outgoing lane) (Varaiya 2013).
- :class:`GreedyQueueController`: green phase whose protected (``G``) links serve the most
  halting vehicles (permissive ``g`` links do not count, so protected-left phases get chosen).

``min_hold`` (decisions) keeps a chosen green for at least that many decisions (default 1
for max-pressure/greedy, i.e. free choice every ``delta_t``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from forl_ma.envs.tsc.traffic_signal import TrafficSignal


class Controller:
    """Base class: ``act(observation, info) -> int`` (green-phase index)."""

    def __init__(self, signal: TrafficSignal) -> None:
        self.signal = signal

    def reset(self) -> None:
        """Forget episode state (call after ``env.reset``)."""

    def choose(self, info: Mapping[str, Any]) -> int:  # pragma: no cover - abstract
        raise NotImplementedError

    def act(self, observation: np.ndarray | None, info: Mapping[str, Any]) -> int:
        mask = info.get("action_mask")
        if mask is not None and int(np.sum(mask)) == 1:
            return int(np.argmax(mask))
        a = int(self.choose(info))
        if mask is not None and not mask[a]:
            return int(info["green_phase"])
        return a

    __call__ = act


class FixedTimeController(Controller):
    """The network's own fixed-time program as phase choices (see module docstring)."""

    def choose(self, info: Mapping[str, Any]) -> int:
        return self.signal.fixed_time_green(float(info["sim_time"]))


class ActuatedController(Controller):
    """SUMO's actuated program runs the light; the env must be built with :meth:`env_kwargs`."""

    @staticmethod
    def env_kwargs(*agents: str) -> dict[str, dict[str, str]]:
        """``{"sumo_programs": {agent: "actuated", ...}}`` to pass to the env constructor."""
        return {"sumo_programs": {a: "actuated" for a in agents}}

    def choose(self, info: Mapping[str, Any]) -> int:
        return int(info["green_phase"])

    def act(self, observation: np.ndarray | None, info: Mapping[str, Any]) -> int:
        return int(info["green_phase"])


class _HoldingController(Controller):
    def __init__(self, signal: TrafficSignal, min_hold: int = 1) -> None:
        super().__init__(signal)
        if min_hold < 1:
            raise ValueError(f"min_hold must be >= 1 decision, got {min_hold}")
        self.min_hold = int(min_hold)
        self.reset()

    def reset(self) -> None:
        self._held, self._last = 0, None

    def scores(self, info: Mapping[str, Any]) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def choose(self, info: Mapping[str, Any]) -> int:
        if self._last is not None and self._held < self.min_hold:
            self._held += 1
            return self._last
        s = self.scores(info)
        current = int(info.get("green_phase", 0))
        best = int(np.argmax(s))
        if s[current] >= s[best]:  # ties keep the current green (no needless yellow)
            best = current
        if best != self._last:
            self._held = 1
        else:
            self._held += 1
        self._last = best
        return best


class MaxPressureController(_HoldingController):
    """Max-pressure: argmax over greens of Σ_(in,out) green (N_in − N_out)."""

    def scores(self, info: Mapping[str, Any]) -> np.ndarray:
        n_in = np.asarray(info["incoming_vehicles"], dtype=float)
        n_out = np.asarray(info["outgoing_vehicles"], dtype=float)
        return np.array([sum(n_in[i] - n_out[o] for i, o in mv) for mv in self.signal.phase_movements])


class GreedyQueueController(_HoldingController):
    """Greedy longest queue: argmax over greens of the halting vehicles on their lanes."""

    def scores(self, info: Mapping[str, Any]) -> np.ndarray:
        q = np.asarray(info["incoming_halting"], dtype=float)
        return np.array([q[list(lanes)].sum() if lanes else 0.0 for lanes in self.signal.phase_priority_lanes])


CONTROLLERS = {
    "fixed_time": FixedTimeController,
    "actuated": ActuatedController,
    "max_pressure": MaxPressureController,
    "greedy": GreedyQueueController,
}


def make_controllers(env, kind: str, **kwargs: Any) -> dict[str, Controller]:
    """One controller of ``kind`` (a key of :data:`CONTROLLERS`) per agent of ``env``."""
    try:
        cls = CONTROLLERS[kind]
    except KeyError:
        raise ValueError(f"unknown controller {kind!r}; known: {sorted(CONTROLLERS)}") from None
    return {a: cls(env.signals[a], **kwargs) for a in env.possible_agents}
