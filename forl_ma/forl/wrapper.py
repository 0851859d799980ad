"""The FoRL wrapper: any PettingZoo ``ParallelEnv`` → the same env with forecasting agents.

For each chosen agent with horizon L (paper section 4):

- the action space becomes (A_t, Â_{t+1}, …, Â_{t+L-1}) (eq. 4–6, :mod:`forl_ma.forl.layout`);
  only A_t reaches the wrapped env;
- the observation is S_t ⊕ the previous step's L-1 forecasts (eq. 7), unless ``feedback=False``
  (the FoRL_-FAO ablation of Table 3), in which case the env's observation passes unchanged;
- the reward is r* = r_env + r_pred with the RC term of eq. 8 (κ = 0 disables it);
- ``infos[agent]`` gains ``"r_env"``, ``"r_pred"``, ``"forecast"`` (this step's L announced actions,
  executed one first: shape (L,) int64 or (L, d)) and ``"forecast_hits"`` (discrete) /
  ``"forecast_errors"`` (continuous): {h: outcome} for the IF(h) windows that closed this step;
- when a ``channel`` is given, each step's announcement is published as a
  :class:`forl_ma.channels.Forecast` before the env advances, so participants inside the env
  read it while the step runs.

Agents not chosen pass through untouched. The wrapper never knows what simulator it wraps.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv
from pettingzoo.utils.wrappers import BaseParallelWrapper

from forl_ma.forl.ledger import ForecastLedger
from forl_ma.forl.layout import (
    PrimitiveAction,
    augment_action_space,
    augment_observation_space,
    encode_feedback,
)


class Announcement(NamedTuple):
    """An augmented action together with the policy's probability of each announced element.

    Pass it as an agent's action to :meth:`FoRLWrapper.step` when receivers filter by
    confidence: the probabilities travel with the action into the published
    :class:`~forl_ma.channels.Forecast`.

    Attributes:
        actions: the augmented action Ã_t (eq. 4), as the agent's action space holds it.
        probabilities: shape (L,), in [0, 1], or None.
    """

    actions: Any
    probabilities: Any = None


class _AgentState:
    """What the wrapper keeps per FoRL agent."""

    def __init__(self, agent: str, primitive: PrimitiveAction, obs_space: spaces.Space, wrapper: "FoRLWrapper"):
        self.primitive = primitive
        self.env_obs_space = obs_space
        self.action_space = augment_action_space(primitive, wrapper.horizon)
        self.observation_space = (
            augment_observation_space(obs_space, primitive, wrapper.horizon) if wrapper.feedback else obs_space
        )
        self.env_obs_size = int(spaces.flatdim(obs_space)) if wrapper.feedback else None
        self.flat_box_obs = isinstance(obs_space, spaces.Box) and len(obs_space.shape) == 1
        self.obs_dim = int(self.observation_space.shape[0]) if wrapper.feedback else None
        self.obs_dtype = self.observation_space.dtype
        self.action_shape = self.action_space.shape
        self.outcome_key = "forecast_hits" if primitive.discrete else "forecast_errors"
        self.ledger = ForecastLedger(wrapper.horizon, wrapper.kappa, wrapper.beta, primitive.discrete)
        self.last_time: float | None = None
        self.next_probabilities: np.ndarray | None = None


class FoRLWrapper(BaseParallelWrapper):
    """Make chosen agents of a PettingZoo ``ParallelEnv`` announce their next L actions.

    Args:
        env: any PettingZoo ParallelEnv.
        horizon: L ≥ 1, number of announced actions per step (executed one included).
        kappa: κ ≥ 0, RC weight per mismatching forecast (eq. 8), in reward units.
        beta: β ∈ (0, 1], geometric decay over forecast distance (eq. 8).
        feedback: append the previous step's forecasts to the observation (eq. 7).
        agents: the agents to equip; default all ``env.possible_agents``.
        channel: optional object with ``publish(message)``; receives one
            :class:`~forl_ma.channels.Forecast` per FoRL agent and step.
        step_length: decision step [s] written into published messages; when the env's infos
            carry ``"sim_time"`` that time stamps the message, else ``step index × step_length``.
    """

    def __init__(
        self,
        env: ParallelEnv,
        horizon: int,
        kappa: float = 0.0,
        beta: float = 1.0,
        feedback: bool = True,
        agents: list[str] | tuple[str, ...] | None = None,
        channel: Any = None,
        step_length: float = 1.0,
    ):
        super().__init__(env)
        if isinstance(horizon, bool) or not isinstance(horizon, (int, np.integer)) or horizon < 1:
            raise ValueError(f"horizon must be an integer ≥ 1, got {horizon!r}")
        if not (math.isfinite(kappa) and kappa >= 0):
            raise ValueError(f"kappa must be a finite number ≥ 0, got {kappa!r}")
        if not (math.isfinite(beta) and 0 < beta <= 1):
            raise ValueError(f"beta must be in (0, 1], got {beta!r}")
        if channel is not None and not callable(getattr(channel, "publish", None)):
            raise TypeError(f"channel must have a publish(message) method, got {type(channel).__name__}")
        if not (math.isfinite(step_length) and step_length > 0):
            raise ValueError(f"step_length must be > 0 seconds, got {step_length!r}")
        self.horizon = int(horizon)
        self.kappa = float(kappa)
        self.beta = float(beta)
        self.feedback = bool(feedback)
        self.channel = channel
        self.step_length = float(step_length)
        possible = list(env.possible_agents)
        chosen = possible if agents is None else list(agents)
        unknown = [a for a in chosen if a not in possible]
        if unknown:
            raise KeyError(f"FoRL agents {unknown} are not in the env's possible_agents {possible}")
        self.forl_agents: tuple[str, ...] = tuple(chosen)
        self._state = {
            a: _AgentState(a, PrimitiveAction.of(env.action_space(a), a), env.observation_space(a), self)
            for a in self.forl_agents
        }
        self._step_index = 0
        self.metadata = dict(getattr(env, "metadata", {}))
        self.render_mode = getattr(env, "render_mode", None)

    # ------------------------------------------------------------------ spaces
    def action_space(self, agent: str) -> spaces.Space:
        st = self._state.get(agent)
        return st.action_space if st is not None else self.env.action_space(agent)

    def observation_space(self, agent: str) -> spaces.Space:
        st = self._state.get(agent)
        return st.observation_space if st is not None else self.env.observation_space(agent)

    @property
    def action_spaces(self) -> dict[str, spaces.Space]:
        return {a: self.action_space(a) for a in self.possible_agents}

    @property
    def observation_spaces(self) -> dict[str, spaces.Space]:
        return {a: self.observation_space(a) for a in self.possible_agents}

    def primitive_action_space(self, agent: str) -> spaces.Space:
        """The wrapped env's own action space of ``agent`` (what A_t lives in)."""
        return self.env.action_space(agent)

    def split_observation(self, agent: str, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Split a FoRL observation into (flattened env observation, feedback part of eq. 7)."""
        st = self._state[agent]
        obs = np.asarray(obs)
        if st.env_obs_size is None:
            return spaces.flatten(st.env_obs_space, obs), np.zeros(0, dtype=np.float32)
        return obs[: st.env_obs_size], obs[st.env_obs_size :]

    # ------------------------------------------------------------------ dynamics
    def reset(self, seed: int | None = None, options: dict | None = None):
        obs, infos = self.env.reset(seed=seed, options=options)
        self._step_index = 0
        if seed is not None:
            for i, agent in enumerate(self.forl_agents):
                self._state[agent].action_space.seed(seed + i)
        obs, infos = dict(obs), dict(infos)
        for agent, st in self._state.items():
            st.ledger.reset()
            st.last_time = _sim_time(infos.get(agent))
            if agent in infos and "action_mask" in infos[agent]:
                infos[agent] = {**infos[agent], "action_mask": self._augment_mask(infos[agent]["action_mask"])}
            if agent in obs:
                obs[agent] = self._augment_obs(agent, obs[agent], None)
        return obs, infos

    def step(self, actions: dict[str, Any]):
        live = self.env.agents
        for agent in actions:
            if agent not in live:
                raise KeyError(f"actions for agents {[a for a in actions if a not in live]} that are not live; "
                               f"live agents: {list(live)}")
        env_actions = dict(actions)
        announced: list[tuple[str, _AgentState, Any, Any, np.ndarray]] = []
        for agent, st in self._state.items():
            if agent not in live:
                continue
            if agent not in actions:
                raise KeyError(f"missing action for FoRL agent {agent!r}")
            action = actions[agent]
            if isinstance(action, Announcement):
                if action.probabilities is not None:
                    self.set_forecast_probabilities(agent, action.probabilities)
                action = action.actions
            executed, forecasts, full = self._split_action(agent, st, action)
            env_actions[agent] = executed
            announced.append((agent, st, executed, forecasts, full))
            if self.channel is not None:
                self._publish(agent, st, full)
        obs, rewards, terms, truncs, infos = self.env.step(env_actions)
        self._step_index += 1
        obs, rewards, infos = dict(obs), dict(rewards), dict(infos)
        for agent, st, executed, forecasts, full in announced:
            r_env = float(rewards.get(agent, 0.0))
            r_pred, resolved = st.ledger.record(executed, forecasts)
            info = dict(infos.get(agent, ()))
            info["r_env"] = r_env
            info["r_pred"] = r_pred
            info["forecast"] = full
            info[st.outcome_key] = resolved
            if "action_mask" in info:
                info["action_mask"] = self._augment_mask(info["action_mask"])
            st.last_time = float(info["sim_time"]) if "sim_time" in info else None
            infos[agent] = info
            rewards[agent] = r_env + r_pred
            if agent in obs:
                obs[agent] = self._augment_obs(agent, obs[agent], forecasts)
        return obs, rewards, terms, truncs, infos

    # ------------------------------------------------------------------ helpers
    def _split_action(self, agent: str, st: _AgentState, action: Any):
        """Validate an augmented action; return (A_t for the env, forecasts, full announcement)."""
        if st.primitive.discrete:
            # fast path (what SB3 sends): an integer array of shape (L,)
            if type(action) is np.ndarray and action.dtype.kind in "iu" and action.shape == st.action_shape:
                values = action.tolist()
                if min(values) < 0 or max(values) >= st.primitive.size:
                    raise ValueError(f"action {action!r} for agent {agent!r} is outside its space {st.action_space}")
                return values[0], values[1:], action.astype(np.int64)
            arr = np.asarray(action)
            if arr.dtype.kind == "f":
                if not np.all(np.isfinite(arr)):
                    raise ValueError(f"action for agent {agent!r} contains NaN or inf: {arr}")
                if not np.all(arr == np.round(arr)):
                    raise ValueError(f"action for agent {agent!r} must be integers, got {arr}")
            elif arr.dtype.kind not in "iu":
                raise ValueError(f"action {arr!r} for agent {agent!r} is outside its space {st.action_space}")
            values = [int(v) for v in arr.reshape(-1).tolist()]
            if len(values) != self.horizon or min(values) < 0 or max(values) >= st.primitive.size:
                raise ValueError(f"action {arr!r} for agent {agent!r} is outside its space {st.action_space}")
            return values[0], values[1:], np.array(values, dtype=np.int64)
        arr = np.asarray(action)
        if arr.dtype.kind not in "iuf" or arr.size != self.horizon * st.primitive.size:
            raise ValueError(f"action {arr!r} for agent {agent!r} is outside its space {st.action_space}")
        flat = arr.astype(st.primitive.space.dtype).reshape(-1)
        if not np.all(np.isfinite(flat)):
            raise ValueError(f"action for agent {agent!r} contains NaN or inf: {arr}")
        box = st.action_space
        if np.any(flat < box.low) or np.any(flat > box.high):
            raise ValueError(f"action {arr!r} for agent {agent!r} is outside its space {box}")
        full = flat.reshape(self.horizon, st.primitive.size)
        return full[0].copy(), full[1:], full

    def _augment_obs(self, agent: str, obs: Any, forecasts) -> Any:
        """S_t ⊕ encode_feedback(forecasts) (eq. 7) as one new array of the augmented space."""
        st = self._state[agent]
        if not self.feedback:
            return obs
        if st.flat_box_obs and st.primitive.discrete:  # the common case, without temporaries
            out = np.zeros(st.obs_dim, dtype=st.obs_dtype)
            d = st.env_obs_size
            out[:d] = obs
            if forecasts is not None:
                n = st.primitive.size
                for k, f in enumerate(forecasts):
                    out[d + k * n + f] = 1.0
            return out
        if st.flat_box_obs:
            flat = np.asarray(obs, dtype=st.obs_dtype)
        else:
            flat = spaces.flatten(st.env_obs_space, obs).astype(st.obs_dtype, copy=False)
        fb = encode_feedback(forecasts, st.primitive, self.horizon)
        return np.concatenate([flat, fb.astype(st.obs_dtype, copy=False)])

    def _augment_mask(self, mask: np.ndarray) -> tuple[np.ndarray, ...]:
        """An env's ``action_mask`` (n,) constrains the executed action only: the forecasts of
        later steps stay free. Returned as MultiDiscrete's per-slot mask tuple."""
        mask = np.asarray(mask, dtype=np.int8)
        free = np.ones_like(mask)
        return (mask,) + tuple(free for _ in range(self.horizon - 1))

    def set_forecast_probabilities(self, agent: str, probabilities: np.ndarray) -> None:
        """Attach the policy's probability of each announced action (shape (L,), in [0, 1]) to
        ``agent``'s *next* published message (used by confidence filters); cleared after it."""
        if agent not in self._state:
            raise KeyError(f"{agent!r} is not a FoRL agent of this wrapper; FoRL agents: {list(self.forl_agents)}")
        probs = np.asarray(probabilities, dtype=np.float64).reshape(-1)
        if probs.shape != (self.horizon,) or not np.all((probs >= 0) & (probs <= 1)):
            raise ValueError(f"probabilities for {agent!r} must be {self.horizon} values in [0, 1], got {probabilities!r}")
        self._state[agent].next_probabilities = probs

    def _publish(self, agent: str, st: _AgentState, full: np.ndarray) -> None:
        from forl_ma.channels import Forecast  # the channel package is optional at import time

        time = st.last_time if st.last_time is not None else self._step_index * self.step_length
        probs, st.next_probabilities = st.next_probabilities, None
        self.channel.publish(
            Forecast(sender=agent, time=time, step_length=self.step_length, actions=full, probabilities=probs)
        )


def _sim_time(info: dict | None) -> float | None:
    if info and "sim_time" in info:
        return float(info["sim_time"])
    return None
