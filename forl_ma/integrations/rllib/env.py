"""Any env the library builds (:class:`~forl_ma.envs.spec.EnvSpec`) as an RLlib env.

:func:`make_rllib_env` builds the env with :func:`~forl_ma.envs.spec.build_env` (FoRL wrapper,
forecast sharing, GLOSA and all) and adapts it:

* one agent (``lunarlander_v0``, ``highway_v0``, any one-agent PettingZoo env) →
  :class:`FoRLGymEnv`, a plain ``gymnasium.Env``: RLlib's single-agent path (vectorised
  ``gym.make_vec`` env runners, one default module, no agent→module mapping), its fastest;
* several agents → :class:`FoRLMultiAgentEnv`, an RLlib ``MultiAgentEnv`` (terminateds /
  truncateds with ``"__all__"``), one shared policy by default (:mod:`.config`).

Action masks: RLlib reads no masks from infos, so for an env that declares
``action_masking`` (:func:`~forl_ma.agents.masking.declares_action_masks`) each masked
agent's observation becomes ``{"action_mask": Box(0, 1, (size,)), "observations": obs}``
where the mask is the info's mask flattened (one row over the L slots of the augmented
action, :func:`~forl_ma.agents.masking.flat_mask`); RLlib's action-masking module applies it
to the logits (:mod:`.config`).

Episode bookkeeping: each agent's r_env / r_pred and the IF(h) windows of its infos are
folded with the library's :class:`~forl_ma.forl.outcomes.ForecastStats` while the episode
runs; the last info of the agent's episode carries the totals under ``"forl_episode"``
(:class:`EpisodeTally.summary`), which :mod:`.callbacks` reports. So the numbers are those
of the FoRL wrapper's own infos, however RLlib chunks or vectorises episodes.

The env reads ``env_config["env_spec"]`` (an :class:`EnvSpec` or its ``to_dict()``); the
classes are passed to RLlib directly (``config.environment(env=cls)``), so a restored
checkpoint needs no registration; :func:`register_env` registers a name as well.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from forl_ma.agents.masking import declares_action_masks, flat_mask, mask_size
from forl_ma.envs.spec import EnvSpec, build_env
from forl_ma.forl.outcomes import ForecastStats
from forl_ma.runs.config import spec_from_dict

__all__ = [
    "MASK_KEY",
    "OBS_KEY",
    "SHARED_POLICY",
    "EpisodeTally",
    "FoRLGymEnv",
    "env_class",
    "env_spec_of",
    "make_rllib_env",
    "register_env",
]

#: keys of a masked agent's Dict observation (what RLlib's action-masking module reads)
MASK_KEY, OBS_KEY = "action_mask", "observations"
#: the one RLlib module (policy) that every agent of a multi-agent env maps to
SHARED_POLICY = "shared"
#: the info key holding an agent's episode totals (on its episode's last info)
SUMMARY_KEY = "forl_episode"


def env_spec_of(env_config: Mapping[str, Any] | EnvSpec) -> EnvSpec:
    """The :class:`EnvSpec` in an RLlib ``env_config`` (``{"env_spec": EnvSpec or dict}``)."""
    if isinstance(env_config, EnvSpec):
        return env_config
    spec = env_config.get("env_spec") if isinstance(env_config, Mapping) else None
    if isinstance(spec, EnvSpec):
        return spec
    if isinstance(spec, Mapping):
        return spec_from_dict(EnvSpec, dict(spec), "env_config.env_spec")
    raise TypeError(
        "the RLlib env_config needs 'env_spec': an EnvSpec (forl_ma.envs.spec) or its to_dict(); "
        f"got {dict(env_config) if isinstance(env_config, Mapping) else env_config!r}"
    )


class EpisodeTally:
    """One agent's episode totals from the FoRL wrapper's infos: Σ r_env, Σ r_pred [reward
    units], steps, and the IF(h) / ERR(h) window outcomes (:class:`ForecastStats`)."""

    def __init__(self) -> None:
        self.r_env = self.r_pred = 0.0
        self.steps = 0
        self.stats = ForecastStats()

    def add(self, reward: float, info: Mapping[str, Any]) -> None:
        """One step: the shaped ``reward`` and the agent's info (``r_env`` is the reward
        without RC when the FoRL wrapper is on; without it ``reward`` is r_env)."""
        self.r_env += float(info.get("r_env", reward))
        self.r_pred += float(info.get("r_pred", 0.0))
        self.steps += 1
        self.stats.add_info(info)

    def summary(self) -> dict[str, Any]:
        """``{"r_env", "r_pred", "steps", "prefix": "IF"|"ERR", "sums": {"h": Σ outcome},
        "counts": {"h": windows}}`` (h as text, as info keys must be): sums and counts pool
        over episodes and runners."""
        rates = self.stats.rates()
        counts = {h: self.stats.count(h) for h in rates}
        return {
            "r_env": self.r_env,
            "r_pred": self.r_pred,
            "steps": self.steps,
            "prefix": self.stats.prefix,
            "sums": {str(h): rates[h] * counts[h] for h in rates},
            "counts": {str(h): n for h, n in counts.items()},
        }


def _str_keys(info: dict) -> dict:
    """``info`` with the integer keys of its dict values (``forecast_hits`` {h: hit}) as strings:
    gymnasium's vector envs, which RLlib's env runners use, take string info keys only."""
    out = dict(info)
    for k, v in info.items():
        if isinstance(v, dict) and any(not isinstance(kk, str) for kk in v):
            out[k] = {str(kk): vv for kk, vv in v.items()}
    return out


class _Adapter:
    """What both RLlib envs share: the built env, its masked agents, observations, tallies."""

    def _setup(self, env_config: Mapping[str, Any] | EnvSpec) -> None:
        self.env_spec = env_spec_of(env_config)
        self.par = build_env(self.env_spec)
        masking = declares_action_masks(self.par)
        self._mask_sizes: dict[str, int] = {}
        self._obs_spaces: dict[str, spaces.Space] = {}
        for a in self.par.possible_agents:
            space = self.par.observation_space(a)
            size = mask_size(self.par.action_space(a)) if masking else None
            if size is not None:
                self._mask_sizes[a] = size
                space = spaces.Dict({MASK_KEY: spaces.Box(0.0, 1.0, (size,), np.float32), OBS_KEY: space})
            self._obs_spaces[a] = space
        self._tallies: dict[str, EpisodeTally] = {}

    @property
    def masked(self) -> bool:
        """Whether observations carry ``action_mask`` (the env declares masks, actions are discrete)."""
        return bool(self._mask_sizes)

    def _obs(self, agent: str, obs: Any, info: Mapping[str, Any]) -> Any:
        size = self._mask_sizes.get(agent)
        if size is None:
            return obs
        mask = info.get("action_mask")
        row = np.ones(size, np.float32) if mask is None else flat_mask(mask, size, agent).astype(np.float32)
        return {MASK_KEY: row, OBS_KEY: obs}

    def _tally(self, agent: str, reward: float, info: dict, done: bool) -> dict:
        tally = self._tallies.setdefault(agent, EpisodeTally())
        tally.add(reward, info)
        if done:
            info = {**info, SUMMARY_KEY: tally.summary()}
            self._tallies.pop(agent)
        return _str_keys(info)

    def close(self) -> None:
        self.par.close()


class FoRLGymEnv(_Adapter, gym.Env):
    """A one-agent env of the library as a ``gymnasium.Env`` (RLlib's single-agent path).

    Args:
        env_config: ``{"env_spec": EnvSpec}`` (RLlib's ``env_config``) or the EnvSpec.
    Raises:
        ValueError: the env has more than one agent (use :class:`FoRLMultiAgentEnv`).
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(self, env_config: Mapping[str, Any] | EnvSpec):
        self._setup(env_config)
        agents = list(self.par.possible_agents)
        if len(agents) != 1:
            self.par.close()
            raise ValueError(f"FoRLGymEnv needs a one-agent env, {self.env_spec.label} has agents {agents}")
        self.agent = agents[0]
        self.observation_space = self._obs_spaces[self.agent]
        self.action_space = self.par.action_space(self.agent)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        obs, infos = self.par.reset(seed=seed, options=options)
        self._tallies.clear()
        info = _str_keys(dict(infos.get(self.agent, {})))
        return self._obs(self.agent, obs[self.agent], info), info

    def step(self, action):
        a = self.agent
        obs, rewards, terms, truncs, infos = self.par.step({a: action})
        term, trunc = bool(terms.get(a, False)), bool(truncs.get(a, False))
        reward = float(rewards.get(a, 0.0))
        info = self._tally(a, reward, dict(infos.get(a, {})), term or trunc)
        return self._obs(a, obs[a], info), reward, term, trunc, info


def _multi_agent_class():
    """:class:`FoRLMultiAgentEnv`, made on first use (it subclasses RLlib's MultiAgentEnv)."""
    global _MULTI_AGENT_CLASS
    if _MULTI_AGENT_CLASS is not None:
        return _MULTI_AGENT_CLASS
    from ray.rllib.env.multi_agent_env import MultiAgentEnv

    class FoRLMultiAgentEnv(_Adapter, MultiAgentEnv):
        """A multi-agent env of the library as an RLlib ``MultiAgentEnv``.

        Args:
            env_config: ``{"env_spec": EnvSpec}`` (RLlib's ``env_config``) or the EnvSpec.
        """

        def __init__(self, env_config: Mapping[str, Any] | EnvSpec):
            self._setup(env_config)
            self.possible_agents = list(self.par.possible_agents)
            self.agents: list[str] = []
            self.observation_spaces = dict(self._obs_spaces)
            self.action_spaces = {a: self.par.action_space(a) for a in self.possible_agents}
            super().__init__()

        def reset(self, *, seed: int | None = None, options: dict | None = None):
            obs, infos = self.par.reset(seed=seed, options=options)
            self._tallies.clear()
            self.agents = list(self.par.agents)
            infos = {a: _str_keys(dict(infos.get(a, {}))) for a in obs}
            return {a: self._obs(a, o, infos[a]) for a, o in obs.items()}, infos

        def step(self, action_dict):
            obs, rewards, terms, truncs, infos = self.par.step(dict(action_dict))
            out_obs, out_infos = {}, {}
            for a in set(obs) | set(rewards) | set(infos):
                done = bool(terms.get(a, False) or truncs.get(a, False))
                out_infos[a] = self._tally(a, float(rewards.get(a, 0.0)), dict(infos.get(a, {})), done)
                if a in obs:
                    out_obs[a] = self._obs(a, obs[a], out_infos[a])
            self.agents = list(self.par.agents)
            every = not self.agents
            terminateds = {a: bool(v) for a, v in terms.items()}
            truncateds = {a: bool(v) for a, v in truncs.items()}
            terminateds["__all__"] = every and all(terminateds.values()) if terminateds else every
            truncateds["__all__"] = every and not terminateds["__all__"]
            return out_obs, {a: float(r) for a, r in rewards.items()}, terminateds, truncateds, out_infos

    FoRLMultiAgentEnv.__module__ = __name__
    FoRLMultiAgentEnv.__qualname__ = "FoRLMultiAgentEnv"
    _MULTI_AGENT_CLASS = FoRLMultiAgentEnv
    return FoRLMultiAgentEnv


_MULTI_AGENT_CLASS: Any = None


def __getattr__(name: str) -> Any:  # FoRLMultiAgentEnv: importable by name (pickling) once ray is there
    if name == "FoRLMultiAgentEnv":
        return _multi_agent_class()
    raise AttributeError(name)


def env_class(spec: EnvSpec) -> type:
    """:class:`FoRLGymEnv` for a one-agent env, else ``FoRLMultiAgentEnv`` (builds ``spec``'s
    env once to count its agents; a SUMO env starts no simulation before ``reset``)."""
    env = build_env(spec)
    try:
        n = len(env.possible_agents)
    finally:
        env.close()
    return FoRLGymEnv if n == 1 else _multi_agent_class()


def make_rllib_env(env_config: Mapping[str, Any] | EnvSpec):
    """The RLlib env creator: ``env_config`` (``{"env_spec": ...}``) → FoRLGymEnv or
    FoRLMultiAgentEnv (see :func:`env_class`)."""
    spec = env_spec_of(env_config)
    return env_class(spec)({"env_spec": spec})


def register_env(name: str, spec: EnvSpec | None = None) -> str:
    """Register :func:`make_rllib_env` with Ray Tune under ``name`` (``config.environment(name,
    env_config={"env_spec": spec})``); with ``spec`` the env_config may be left empty."""
    from ray.tune.registry import register_env as _register

    def creator(env_config):
        if spec is not None and "env_spec" not in env_config:
            return make_rllib_env(spec)
        return make_rllib_env(env_config)

    _register(name, creator)
    return name
