"""The FoRL wrapper: any PettingZoo ``ParallelEnv`` → the same env with forecasting agents.

For each chosen agent with horizon L (paper section 4):

- the action space becomes (A_t, Â_{t+1}, …, Â_{t+L-1}) (eq. 4–6, :mod:`forl_ma.forl.layout`);
  only A_t reaches the wrapped env;
- the observation is S_t ⊕ the previous step's L-1 forecasts (eq. 7): one flat Box by default,
  or ``{"obs": S_t, "forecast_feedback": …}`` with ``obs_layout="dict"``; with ``feedback=False``
  (the FoRL_-FAO ablation of Table 3) the env's observation passes unchanged;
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

import dataclasses
import math
from typing import Any, NamedTuple

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv
from pettingzoo.utils.env import AECEnv
from pettingzoo.utils.wrappers import BaseParallelWrapper

from forl_ma.channels.message import Forecast
from forl_ma.forl.layout import ActionLayout
from forl_ma.forl.ledger import ForecastLedger
from forl_ma.forl.spec import ForecastSpec

#: how a FoRL agent's observation holds the eq. 7 feedback
OBS_LAYOUTS = ("flat", "dict")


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

    def __init__(self, agent: str, obs_space: spaces.Space, layout: ActionLayout, spec: ForecastSpec, obs_layout: str):
        self.layout = layout
        self.discrete = layout.discrete
        self.size = layout.size
        self.env_obs_space = obs_space
        self.action_space = layout.action_space()
        self.dict_obs = spec.feedback and obs_layout == "dict"
        if not spec.feedback:
            self.observation_space = obs_space
        elif self.dict_obs:
            self.observation_space = spaces.Dict({"obs": obs_space, "forecast_feedback": layout.feedback_space()})
        else:
            self.observation_space = layout.observation_space(obs_space)
        self.flat = spec.feedback and not self.dict_obs
        self.env_obs_size: int | None = int(spaces.flatdim(obs_space)) if self.flat else None
        self.flat_box_obs = isinstance(obs_space, spaces.Box) and len(obs_space.shape or ()) == 1
        self.obs_dim = int((self.observation_space.shape or (0,))[0]) if self.flat else 0
        self.obs_dtype = self.observation_space.dtype if self.flat else None
        self.outcome_key = "forecast_hits" if layout.discrete else "forecast_errors"
        self.ledger = ForecastLedger(spec, layout.discrete)
        self.last_time: float | None = None


class FoRLWrapper(BaseParallelWrapper):
    """Make chosen agents of a PettingZoo ``ParallelEnv`` announce their next L actions.

    Args:
        env: any PettingZoo ParallelEnv (an AEC env: convert it first with
            ``pettingzoo.utils.conversions.aec_to_parallel``).
        spec: the FoRL settings (horizon L, κ, β, feedback); or give its fields as keywords
            (``horizon=5, kappa=0.1, beta=1.0, feedback=True``; defaults are ForecastSpec's).
        agents: the agents to equip (non-empty, no duplicates); default all ``env.possible_agents``.
        channel: optional object with ``publish(message)``; receives one
            :class:`~forl_ma.channels.Forecast` per FoRL agent and step.
        step_length: decision step [s] written into published messages; when the env's infos
            carry ``"sim_time"`` that time stamps the message, else ``step index × step_length``.
        obs_layout: ``"flat"`` (default): the flattened env observation ⊕ feedback as one Box
            (eq. 7); ``"dict"``: ``{"obs": the env's observation unchanged, "forecast_feedback":
            Box((L-1)·n or (L-1)·d)}`` for SB3's ``MultiInputPolicy`` (CNN on image observations).
            With ``feedback=False`` the env's observation passes unchanged in both layouts.
        **spec_fields: ForecastSpec fields, when ``spec`` is not given.
    Raises:
        TypeError: an AEC env, a non-ForecastSpec ``spec``, both ``spec`` and its fields, a
            bad ``channel`` or an action space FoRL cannot augment.
        ValueError: bad spec values, empty or duplicate ``agents``, a bad ``obs_layout``.
        KeyError: ``agents`` not in ``env.possible_agents``.
    """

    def __init__(
        self,
        env: ParallelEnv,
        spec: ForecastSpec | None = None,
        *,
        agents: list[str] | tuple[str, ...] | None = None,
        channel: Any = None,
        step_length: float = 1.0,
        obs_layout: str = "flat",
        **spec_fields: Any,
    ):
        if isinstance(env, AECEnv):
            name = getattr(env, "metadata", {}).get("name", type(env).__name__)
            raise TypeError(
                f"FoRLWrapper needs a PettingZoo ParallelEnv, got the AEC env {name!r}; convert it with "
                "pettingzoo.utils.conversions.aec_to_parallel(env) first"
            )
        super().__init__(env)
        self.spec = _make_spec(spec, spec_fields)
        if obs_layout not in OBS_LAYOUTS:
            raise ValueError(f"obs_layout must be one of {OBS_LAYOUTS}, got {obs_layout!r}")
        if channel is not None and not callable(getattr(channel, "publish", None)):
            raise TypeError(f"channel must have a publish(message) method, got {type(channel).__name__}")
        if (
            isinstance(step_length, bool)
            or not isinstance(step_length, (int, float, np.integer, np.floating))
            or not (math.isfinite(step_length) and step_length > 0)
        ):
            raise ValueError(f"step_length must be > 0 seconds, got {step_length!r}")
        self.obs_layout = obs_layout
        self.channel = channel
        self.step_length = float(step_length)
        possible = list(env.possible_agents)
        chosen = possible if agents is None else list(agents)
        if not chosen:
            raise ValueError("agents is empty: name at least one agent to equip (or pass None for all)")
        duplicates = sorted({a for a in chosen if chosen.count(a) > 1})
        if duplicates:
            raise ValueError(f"agents lists {duplicates} more than once")
        unknown = [a for a in chosen if a not in possible]
        if unknown:
            raise KeyError(f"FoRL agents {unknown} are not in the env's possible_agents {possible}")
        self.forl_agents: tuple[str, ...] = tuple(chosen)
        self._state = {
            a: _AgentState(
                a,
                env.observation_space(a),
                ActionLayout(env.action_space(a), self.spec.horizon, a),
                self.spec,
                obs_layout,
            )
            for a in self.forl_agents
        }
        self._step_index = 0
        self._was_reset = False
        self.metadata = dict(getattr(env, "metadata", {}))
        self.render_mode = getattr(env, "render_mode", None)

    # ------------------------------------------------------------------ settings
    @property
    def forecast_spec(self) -> ForecastSpec:
        """:attr:`spec` under a name that outer wrappers and VecEnvs forward unambiguously."""
        return self.spec

    @property
    def horizon(self) -> int:
        """L [steps], from :attr:`spec`."""
        return self.spec.horizon

    @property
    def kappa(self) -> float:
        """κ of eq. 8, from :attr:`spec`."""
        return self.spec.kappa

    @property
    def beta(self) -> float:
        """β of eq. 8, from :attr:`spec`."""
        return self.spec.beta

    @property
    def feedback(self) -> bool:
        """Whether eq. 7's feedback is in the observation, from :attr:`spec`."""
        return self.spec.feedback

    def layout(self, agent: str) -> ActionLayout:
        """The augmented-action layout of FoRL agent ``agent``."""
        if agent not in self._state:
            raise KeyError(f"{agent!r} is not a FoRL agent of this wrapper; FoRL agents: {list(self.forl_agents)}")
        return self._state[agent].layout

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

    def split_observation(self, agent: str, obs: Any) -> tuple[Any, np.ndarray]:
        """Split a FoRL observation into (flattened env observation, feedback part of eq. 7)."""
        st = self._state[agent]
        if st.dict_obs:
            return spaces.flatten(st.env_obs_space, obs["obs"]), np.asarray(obs["forecast_feedback"])
        if st.env_obs_size is None:  # feedback off: the env's own observation
            return spaces.flatten(st.env_obs_space, obs), np.zeros(0, dtype=np.float32)
        obs = np.asarray(obs)
        return obs[: st.env_obs_size], obs[st.env_obs_size :]

    # ------------------------------------------------------------------ dynamics
    def reset(self, seed: int | None = None, options: dict | None = None):
        obs, infos = self.env.reset(seed=seed, options=options)
        self._step_index = 0
        self._was_reset = True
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
                obs[agent] = self._augment_obs(st, obs[agent], None)
        return obs, infos

    def step(self, actions: dict[str, Any]):
        """Validate the whole action dict, publish the announcements, then step the env.

        Nothing is published and the env does not step when any action is rejected, so a
        corrected retry continues the same episode.

        Raises:
            RuntimeError: before the first :meth:`reset`.
            KeyError: actions for agents that are not live, or a live FoRL agent without one.
            ValueError: an action outside its space or with NaN/inf; bad probabilities.
        """
        if not self._was_reset:
            raise RuntimeError("FoRLWrapper.step called before reset(); call env.reset() first")
        live = self.env.agents
        for agent in actions:
            if agent not in live:
                raise KeyError(
                    f"actions for agents {[a for a in actions if a not in live]} that are not live; "
                    f"live agents: {list(live)}"
                )
        env_actions = dict(actions)
        announced: list[tuple[str, _AgentState, Any, Any, np.ndarray, np.ndarray | None]] = []
        for agent, st in self._state.items():
            if agent not in live:
                continue
            if agent not in actions:
                raise KeyError(f"missing action for FoRL agent {agent!r}")
            action = actions[agent]
            probs = None
            if isinstance(action, Announcement):
                if action.probabilities is not None:
                    probs = self._check_probabilities(agent, action.probabilities)
                action = action.actions
            executed, forecasts, full = st.layout.split(action)
            env_actions[agent] = executed
            announced.append((agent, st, executed, forecasts, full, probs))
        if len(env_actions) > len(announced):
            for agent, action in env_actions.items():
                if agent not in self._state:
                    _check_finite(agent, action)
        if self.channel is not None:
            for agent, st, _, _, full, probs in announced:
                self._publish(agent, st, full, probs)
        obs, rewards, terms, truncs, infos = self.env.step(env_actions)
        self._step_index += 1
        obs, rewards, infos = dict(obs), dict(rewards), dict(infos)
        for agent, st, executed, forecasts, full, _ in announced:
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
                obs[agent] = self._augment_obs(st, obs[agent], forecasts)
        return obs, rewards, terms, truncs, infos

    # ------------------------------------------------------------------ helpers
    def _augment_obs(self, st: _AgentState, obs: Any, forecasts) -> Any:
        """S_t ⊕ feedback(forecasts) (eq. 7) in the agent's observation layout."""
        if st.flat:
            out = np.zeros(st.obs_dim, dtype=st.obs_dtype)
            d = int(st.env_obs_size or 0)
            out[:d] = obs if st.flat_box_obs else spaces.flatten(st.env_obs_space, obs)
            st.layout.write_feedback(out, d, forecasts)  # forecasts: the ledger-ready ints / (L-1, d)
            return out
        if st.dict_obs:
            return {"obs": obs, "forecast_feedback": st.layout.encode_feedback(forecasts)}
        return obs

    def _augment_mask(self, mask: np.ndarray) -> tuple[np.ndarray, ...]:
        """An env's ``action_mask`` (n,) constrains the executed action only: the forecasts of
        later steps stay free. Returned as MultiDiscrete's per-slot mask tuple."""
        mask = np.asarray(mask, dtype=np.int8)
        free = np.ones_like(mask)
        return (mask,) + tuple(free for _ in range(self.horizon - 1))

    def _check_probabilities(self, agent: str, probabilities: Any) -> np.ndarray:
        """The probability of each announced element as an array (L,), validated."""
        probs = np.asarray(probabilities, dtype=np.float64).reshape(-1)
        if probs.shape != (self.horizon,) or not np.all((probs >= 0) & (probs <= 1)):
            raise ValueError(
                f"probabilities for {agent!r} must be {self.horizon} values in [0, 1], got {probabilities!r}"
            )
        return probs

    def _publish(self, agent: str, st: _AgentState, full: np.ndarray, probs: np.ndarray | None) -> None:
        time = st.last_time if st.last_time is not None else self._step_index * self.step_length
        self.channel.publish(
            Forecast(sender=agent, time=time, step_length=self.step_length, actions=full, probabilities=probs)
        )


def _make_spec(spec: ForecastSpec | None, fields: dict[str, Any]) -> ForecastSpec:
    """The wrapper's ForecastSpec from ``spec`` or from its fields given as keywords."""
    if spec is not None:
        if not isinstance(spec, ForecastSpec):
            raise TypeError(
                f"spec must be a ForecastSpec, got {type(spec).__name__} {spec!r}; "
                "give the horizon as a keyword: FoRLWrapper(env, horizon=L)"
            )
        if fields:
            raise TypeError(f"give either spec or its fields, not both (got spec and {sorted(fields)})")
        return spec
    known = {f.name for f in dataclasses.fields(ForecastSpec)}
    unknown = sorted(set(fields) - known)
    if unknown:
        raise TypeError(
            f"FoRLWrapper got unexpected keyword arguments {unknown}; ForecastSpec fields are {sorted(known)}"
        )
    return ForecastSpec(**fields)


def _check_finite(agent: str, action: Any) -> None:
    """Reject NaN/inf in a pass-through agent's numeric action."""
    if isinstance(action, (float, np.floating)) or (isinstance(action, np.ndarray) and action.dtype.kind == "f"):
        if not np.all(np.isfinite(action)):
            raise ValueError(f"action for agent {agent!r} contains NaN or inf: {action!r}")


def _sim_time(info: dict | None) -> float | None:
    if info and "sim_time" in info:
        return float(info["sim_time"])
    return None
