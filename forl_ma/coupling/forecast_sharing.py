"""Coupled learners: agents observe other agents' *delivered* forecasts (docs/architecture.md).

:class:`ForecastSharingWrapper` appends to an agent's observation what the channel delivered
to it from chosen senders (e.g. on ``arterial_v0`` each signal sees its upstream neighbour's
announced phases), so several FoRL signals coordinate through the channel — with whatever
latency, loss or horizon cap the channel's delivery stages impose.

Encoding (fixed size, declared in :meth:`ForecastSharingWrapper.observation_space`): per
sender s with ``Discrete(n_s)`` actions, ``H·n_s + 1`` values in [0, 1]:

- slot k = 0..H-1: one-hot of the action the newest delivered message of s announces for the
  decision step starting at ``now + k·step_length`` (``Forecast.action_at``), all zeros when
  that step is not announced (beyond the message's horizon, or nothing delivered);
- a final "nothing delivered" flag: 1 when no delivered message of s covers ``now``.

By default (``uniform=True``) every agent gets the same number of sender slots (the largest
neighbour list) of the same width (``H·n_max + 1``), empty slots flagged, so all agents share
one observation space — what the trainers' parameter sharing needs (e.g. the two ends of an
arterial have one neighbour, the middle two).

``now`` is the wrapped env's ``infos[agent]["sim_time"]`` [s] (the traffic envs report it),
else ``step index × step_length``. The agent's own observation comes first (flattened), the
senders follow in the order given. Shape: ``(flatdim(obs) + max_senders·(H·n_max + 1),)``
float32 (``uniform=False``: ``Σ_s (H·n_s + 1)``).

Composition with :class:`~forl_ma.agents.FoRLWrapper` — both orders deliver this step's
announcements, because the FoRL wrapper publishes *before* it calls the inner ``step`` and
this wrapper reads the channel *after* the inner ``step`` returns:

- recommended: ``FoRLWrapper(ForecastSharingWrapper(env, channel, neighbours, horizon=H),
  horizon=L, channel=channel, step_length=env.delta_t)`` — the FoRL wrapper is outermost (as
  the trainers build it), publishes at decision t, the raw env simulates [t, t + Δ), then this
  wrapper builds the neighbour encoding at t + Δ (containing the senders' announcements made
  at t, i.e. their forecasts for t + Δ, t + 2Δ, ...); the FoRL wrapper then appends the agent's
  own feedback (eq. 7);
- ``ForecastSharingWrapper(FoRLWrapper(env, ..., channel=channel), channel, ...)`` gives the
  same neighbour encoding, appended after the FoRL observation.

The wrapper resets the channel at every ``reset`` (``reset_channel=True``), after the inner
reset, so simulation time restarting is allowed.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv
from pettingzoo.utils.wrappers import BaseParallelWrapper

from forl_ma.channels import Channel

__all__ = ["ForecastSharingWrapper", "upstream_neighbours"]


def upstream_neighbours(agents: Sequence[str]) -> dict[str, list[str]]:
    """Chain neighbours: agent i receives from agents i-1 and i+1 (an arterial's lights in
    order, e.g. ``["A0", "B0", "C0"]`` → ``{"A0": ["B0"], "B0": ["A0", "C0"], "C0": ["B0"]}``)."""
    agents = list(agents)
    return {a: [agents[j] for j in (i - 1, i + 1) if 0 <= j < len(agents)] for i, a in enumerate(agents)}


class ForecastSharingWrapper(BaseParallelWrapper):
    """Append other agents' delivered forecasts to chosen agents' observations.

    Args:
        env: a PettingZoo ParallelEnv; every sender must have a ``Discrete`` action space and
            every receiving agent a ``Box`` observation space.
        channel: the :class:`~forl_ma.channels.Channel` the senders publish on (with GLOSA:
            the GLOSA system's channel); None → a new ``Channel(delivery)``. Available as
            :attr:`channel` to give to ``FoRLWrapper(..., channel=...)``.
        neighbours: ``{agent: [sender, ...]}``; agents not listed observe unchanged.
        horizon: H ≥ 1, announced steps encoded per sender.
        step_length: decision step [s]; default the env's ``delta_t`` or 1.0.
        delivery: delivery stages of a channel created here (ignored when one is given).
        reset_channel: reset the channel at every ``reset``.
        uniform: give every agent the same observation space (needed for the trainers'
            parameter sharing): each agent gets ``max_senders`` sender slots of ``H·n_max + 1``
            values (n_max = the largest sender action count), unused slots and positions zero
            with the flag 1; agents not in ``neighbours`` get only empty slots. With
            ``uniform=False`` agents not listed observe unchanged and slots are ``H·n_s + 1``.

    Raises ``ValueError`` / ``TypeError`` for unknown agents, self-loops, non-discrete senders,
    non-Box observations, a bad horizon or step length.
    """

    def __init__(
        self,
        env: ParallelEnv,
        channel: Any = None,
        neighbours: Mapping[str, Sequence[str]] | None = None,
        horizon: int = 5,
        step_length: float | None = None,
        delivery: Any = None,
        reset_channel: bool = True,
        uniform: bool = True,
    ):
        super().__init__(env)
        if isinstance(horizon, bool) or not isinstance(horizon, (int, np.integer)) or horizon < 1:
            raise ValueError(f"horizon must be an integer >= 1, got {horizon!r}")
        if step_length is None:
            step_length = float(getattr(env, "delta_t", 1.0))
        if not (isinstance(step_length, (int, float)) and math.isfinite(step_length) and step_length > 0):
            raise ValueError(f"step_length must be > 0 seconds, got {step_length!r}")
        if channel is None:
            channel = Channel(delivery)
        for name in ("publish", "subscribe", "latest", "reset"):
            if not callable(getattr(channel, name, None)):
                raise TypeError(
                    f"channel must be a forl_ma.channels.Channel (missing {name}()), got {type(channel).__name__}"
                )
        self.channel = channel
        self.horizon = int(horizon)
        self.step_length = float(step_length)
        self.reset_channel = bool(reset_channel)
        possible = list(env.possible_agents)
        if neighbours is None:
            neighbours = upstream_neighbours(possible)
        if not isinstance(neighbours, Mapping):
            raise TypeError(f"neighbours must be a dict {{agent: [senders]}}, got {type(neighbours).__name__}")
        self.neighbours: dict[str, tuple[str, ...]] = {}
        for agent, senders in neighbours.items():
            if agent not in possible:
                raise ValueError(f"neighbours names unknown agent {agent!r}; agents: {possible}")
            senders = (senders,) if isinstance(senders, str) else tuple(senders)
            for s in senders:
                if s not in possible:
                    raise ValueError(f"neighbours[{agent!r}] names unknown sender {s!r}; agents: {possible}")
                if s == agent:
                    raise ValueError(f"neighbours[{agent!r}] lists the agent itself")
            if len(set(senders)) != len(senders):
                raise ValueError(f"neighbours[{agent!r}] lists a sender twice: {senders}")
            self.neighbours[agent] = senders
        self._n_actions: dict[str, int] = {}
        for s in {s for ss in self.neighbours.values() for s in ss}:
            # under a FoRL wrapper the sender's own (primitive) action space counts
            prim = getattr(env, "primitive_action_space", None)
            space = prim(s) if callable(prim) and s in getattr(env, "forl_agents", ()) else env.action_space(s)
            if not isinstance(space, spaces.Discrete):
                raise TypeError(f"sender {s!r} must have a Discrete action space to encode its forecasts, got {space}")
            self._n_actions[s] = int(space.n)
        self.uniform = bool(uniform)
        #: sender slots per receiving agent and one-hot width per slot step
        self._slots = max((len(ss) for ss in self.neighbours.values()), default=0)
        self._width = max(self._n_actions.values(), default=0)
        if self.uniform:  # identical spaces for every agent (parameter sharing)
            self.neighbours = {a: self.neighbours.get(a, ()) for a in possible}
        self._obs_spaces: dict[str, spaces.Space] = {}
        self._base_spaces: dict[str, spaces.Space] = {}
        for agent in possible:
            base = env.observation_space(agent)
            if agent not in self.neighbours:
                self._obs_spaces[agent] = base
                continue
            if not isinstance(base, spaces.Box):
                raise TypeError(f"agent {agent!r} must have a Box observation space, got {base}")
            extra = self.encoding_size(agent)
            low = np.concatenate([np.asarray(base.low, np.float32).reshape(-1), np.zeros(extra, np.float32)])
            high = np.concatenate([np.asarray(base.high, np.float32).reshape(-1), np.ones(extra, np.float32)])
            self._base_spaces[agent] = base
            self._obs_spaces[agent] = spaces.Box(low, high, dtype=np.float32)
        self._receiver = {a: f"coupled:{a}" for a in self.neighbours}
        for agent, senders in self.neighbours.items():
            channel.subscribe(self._receiver[agent], senders=list(senders))
        self._step_index = 0
        self.metadata = dict(getattr(env, "metadata", {}))
        self.render_mode = getattr(env, "render_mode", None)

    # ------------------------------------------------------------------ spaces
    def encoding_size(self, agent: str) -> int:
        """Values appended to ``agent``'s observation: Σ over its senders of ``H·n_s + 1``
        (uniform: ``max_senders · (H·n_max + 1)``)."""
        if self.uniform:
            return self._slots * (self.horizon * self._width + 1)
        return sum(self.horizon * self._n_actions[s] + 1 for s in self.neighbours.get(agent, ()))

    def observation_space(self, agent: str) -> spaces.Space:
        return self._obs_spaces[agent]

    def action_space(self, agent: str) -> spaces.Space:
        return self.env.action_space(agent)

    @property
    def observation_spaces(self) -> dict[str, spaces.Space]:
        return {a: self._obs_spaces[a] for a in self.possible_agents}

    @property
    def action_spaces(self) -> dict[str, spaces.Space]:
        return {a: self.env.action_space(a) for a in self.possible_agents}

    # ------------------------------------------------------------------ dynamics
    def reset(self, seed: int | None = None, options: dict | None = None):
        obs, infos = self.env.reset(seed=seed, options=options)
        if self.reset_channel:
            self.channel.reset(seed)
        self._step_index = 0
        return self._augment(obs, infos, deliver=False), infos

    def step(self, actions: dict[str, Any]):
        obs, rewards, terms, truncs, infos = self.env.step(actions)
        self._step_index += 1
        return self._augment(obs, infos, deliver=True), rewards, terms, truncs, infos

    def encode(self, agent: str, now: float | None) -> np.ndarray:
        """The neighbour encoding of ``agent`` at simulation time ``now`` [s] (None: nothing
        delivered), shape ``(encoding_size(agent),)`` float32 (module docstring)."""
        out = np.zeros(self.encoding_size(agent), dtype=np.float32)
        pos, H, dt = 0, self.horizon, self.step_length
        for s in self.neighbours.get(agent, ()):
            n = self._n_actions[s]
            width = self._width if self.uniform else n
            msg = None if now is None else self.channel.latest(self._receiver[agent], s, now)
            covered = False
            if msg is not None:
                if not msg.discrete:
                    raise ValueError(f"sender {s!r} published a continuous forecast; a Discrete one is needed")
                for k in range(H):
                    a = msg.action_at(now + k * dt)
                    if a is None:
                        continue
                    if not 0 <= a < n:
                        raise ValueError(f"sender {s!r} announced action {a} outside Discrete({n})")
                    out[pos + k * width + a] = 1.0
                    covered = covered or k == 0
            out[pos + H * width] = 0.0 if covered else 1.0
            pos += H * width + 1
        if self.uniform:  # empty slots: nothing delivered
            while pos < out.size:
                out[pos + H * self._width] = 1.0
                pos += H * self._width + 1
        return out

    def _augment(self, obs: dict, infos: dict, deliver: bool) -> dict:
        obs = dict(obs)
        for agent in self.neighbours:
            if agent not in obs:
                continue
            now = None
            if deliver:
                info = infos.get(agent) or {}
                now = float(info["sim_time"]) if "sim_time" in info else self._step_index * self.step_length
            base = np.asarray(obs[agent], dtype=np.float32).reshape(-1)
            obs[agent] = np.concatenate([base, self.encode(agent, now)])
        return obs
