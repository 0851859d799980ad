"""Partner policies: agents of a mixed team that act from a given policy instead of being trained.

A partner acts inside the env runner (in the worker process with ``subprocess=True``), from the
observation and info its env gave it at the previous step, so a partner spec must be picklable or
loadable by path. Accepted specs (:func:`resolve_partner` turns each into a :class:`Partner`):

- a callable ``(obs, info) -> action`` (a scripted policy);
- an object with ``act(obs, info) -> action`` (e.g. the traffic controllers of
  ``forl_ma.envs.tsc.controllers``); its ``reset()``, if any, is called after every env reset;
- :class:`FromEnv` ``(factory)``: ``factory(env, agent)`` builds such an object from the env
  inside the worker (for policies that need the env, like ``MaxPressureController(env.signals[a])``);
- ``"random"``: uniform random actions (:class:`RandomPartner`), honouring ``info["action_mask"]``,
  seeded from the env copy's reset seed and the agent's index;
- an SB3 model (``BaseAlgorithm``) or its policy: its deterministic ``predict`` (only the policy
  travels to the worker);
- a run folder path (``str`` / ``os.PathLike``): loaded in the worker by
  :class:`RunFolderPolicy`, through the run layer's loader (``forl_ma.runs.training:load_run``
  by default);
- :class:`SB3ZipPolicy` ``(path)``: an SB3 ``.zip`` loaded in the worker (by unpickling it: only
  files you made). Spec *strings* (``"module:callable"``, paths) are read by
  :func:`forl_ma.runs.teams.partner_from_string`.

A partner's action must be valid for its agent's action space in the env the vec env steps (the
FoRL-wrapped space if that agent is a FoRL agent); models are checked against the agent's spaces.
"""

from __future__ import annotations

import copy
import importlib
import inspect
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.policies import BasePolicy

from forl_ma.agents.masking import info_masks

#: What a user may pass as one agent's (or one group's) partner policy; see the module docstring.
PartnerSpec = Any


@runtime_checkable
class Partner(Protocol):
    """A resolved partner: one action per call from the agent's latest observation and info."""

    def act(self, obs: Any, info: Mapping[str, Any]) -> Any: ...


@dataclass(frozen=True)
class FromEnv:
    """Build the partner from the env inside the worker: ``factory(env, agent) -> policy``.

    Args:
        factory: picklable callable returning a callable ``(obs, info) -> action`` or an object
            with ``act(obs, info)``.
    """

    factory: Callable[[Any, str], Any]


class CallablePartner:
    """A scripted ``(obs, info) -> action`` callable as a :class:`Partner`."""

    def __init__(self, fn: Callable[[Any, Mapping[str, Any]], Any]):
        self.fn = fn

    def act(self, obs: Any, info: Mapping[str, Any]) -> Any:
        return self.fn(obs, info)


class RandomPartner:
    """Uniform random actions from ``action_space`` (masked by ``info["action_mask"]`` if present).

    Args:
        action_space: the agent's action space (copied, so the env's own space is not reseeded).
        seed: fixed seed; ``None``: seeded by :meth:`seed` at each seeded env reset (the env
            copy's reset seed and the agent's index), from fresh entropy until then.
    """

    def __init__(self, action_space: spaces.Space, seed: int | None = None):
        self.action_space = copy.deepcopy(action_space)
        self._fixed_seed = seed
        self.action_space.seed(seed)

    def seed(self, seed: int | None, agent_index: int = 0) -> None:
        """Reseed from an env reset seed (ignored when a fixed seed was given)."""
        if self._fixed_seed is None and seed is not None:
            ss = np.random.SeedSequence([int(seed), int(agent_index)])
            self.action_space.seed(int(ss.generate_state(1)[0]))

    def act(self, obs: Any, info: Mapping[str, Any]) -> Any:
        mask = info.get("action_mask") if isinstance(info, Mapping) else None
        if mask is not None and isinstance(self.action_space, spaces.Discrete):
            return self.action_space.sample(mask=np.asarray(mask, dtype=np.int8))
        return self.action_space.sample()


class PolicyPartner:
    """An SB3 policy's ``predict(obs, deterministic=...)`` as a :class:`Partner`.

    Args:
        policy: an SB3 ``BasePolicy`` (moved to the CPU).
        deterministic: use the policy's mode (default) rather than sampling.
    """

    def __init__(self, policy: BasePolicy, deterministic: bool = True):
        self.policy = policy.to("cpu")
        self.deterministic = deterministic
        #: a masked policy (sb3-contrib's, FoRL's) acts under ``info["action_mask"]``
        self._masked = "action_masks" in inspect.signature(self.policy.predict).parameters

    def check_spaces(self, agent: str, obs_space: spaces.Space, action_space: spaces.Space) -> None:
        """Raise ``ValueError`` naming ``agent`` if the policy was trained on other spaces."""
        if self.policy.observation_space != obs_space or self.policy.action_space != action_space:
            raise ValueError(
                f"partner policy for agent {agent!r} was trained on {self.policy.observation_space} → "
                f"{self.policy.action_space}, but the agent has {obs_space} → {action_space}"
            )

    def act(self, obs: Any, info: Mapping[str, Any]) -> Any:
        masks = info_masks([info], self.policy.action_space) if self._masked else None
        if masks is not None:
            action, _ = self.policy.predict(obs, deterministic=self.deterministic, action_masks=masks[0])
            return action
        action, _ = self.policy.predict(obs, deterministic=self.deterministic)
        return action


@dataclass(frozen=True)
class RunFolderPolicy:
    """A partner loaded from a run folder when the runner starts (picklable: only the path travels).

    Args:
        path: the run folder (``config.json`` + model).
        loader: ``"module:function"`` returning a model (or a tuple ending with one) for ``path``;
            resolved by name in the worker so the run layer is imported only when used.
        deterministic: see :class:`PolicyPartner`.
    """

    path: str
    loader: str = "forl_ma.runs.training:load_run"
    deterministic: bool = True

    def load(self) -> PolicyPartner:
        """Load the run's policy (``FileNotFoundError``/``ValueError`` from the loader pass through)."""
        module_name, _, attr = self.loader.partition(":")
        if not attr:
            raise ValueError(f"loader must be 'module:function', got {self.loader!r}")
        loaded = getattr(importlib.import_module(module_name), attr)(self.path)
        model = loaded[-1] if isinstance(loaded, tuple) else loaded
        if not hasattr(model, "policy") and hasattr(model, "single"):  # a team run: its one group's model
            model = model.single()
        return PolicyPartner(model.policy, self.deterministic)


@dataclass(frozen=True)
class SB3ZipPolicy:
    """A partner read from an SB3 ``.zip`` when the runner starts (only the path travels).

    Reading unpickles the zip's ``data`` member, which can run code: name only files you made.

    Args:
        path: the ``.zip`` file. deterministic: see :class:`PolicyPartner`.
    """

    path: str
    deterministic: bool = True

    def load(self) -> PolicyPartner:
        """The zip's policy (PPO's loader reads any on-policy SB3 zip's policy, FoRL's included)."""
        model = PPO.load(self.path, device="cpu")
        return PolicyPartner(model.policy, self.deterministic)


def resolve_partner(
    spec: PartnerSpec, agent: str, obs_space: spaces.Space, action_space: spaces.Space, env: Any = None
) -> Partner:
    """Turn one partner spec (see the module docstring) into a :class:`Partner` for ``agent``.

    Args:
        spec: the user's partner spec.
        agent: the agent it controls (for error messages and :class:`FromEnv`).
        obs_space, action_space: the agent's spaces in the env being stepped.
        env: that env (for :class:`FromEnv` factories).
    Returns:
        an object with ``act(obs, info)``.
    Raises:
        ValueError: unknown string spec, or a model trained on other spaces.
        TypeError: a spec of no accepted kind.
    """
    if isinstance(spec, FromEnv):
        spec = spec.factory(env, agent)
    if isinstance(spec, str) and spec == "random":
        return RandomPartner(action_space)
    if isinstance(spec, (str, os.PathLike)):
        spec = RunFolderPolicy(os.fspath(spec))
    if isinstance(spec, (RunFolderPolicy, SB3ZipPolicy)):
        spec = spec.load()
    if isinstance(spec, BaseAlgorithm):
        spec = PolicyPartner(spec.policy)
    if isinstance(spec, BasePolicy):
        spec = PolicyPartner(spec)
    if isinstance(spec, PolicyPartner):
        spec.check_spaces(agent, obs_space, action_space)
        return spec
    if hasattr(spec, "act") and callable(spec.act):
        return spec
    if callable(spec):
        return CallablePartner(spec)
    raise TypeError(
        f"partner for agent {agent!r} must be a callable (obs, info) -> action, an object with "
        f".act(obs, info), 'random', an SB3 model or policy, a run folder path or FromEnv(factory); "
        f"got {type(spec).__name__}"
    )


def to_wire(spec: PartnerSpec) -> PartnerSpec:
    """What of ``spec`` travels to a worker: an SB3 model becomes its CPU policy (models hold
    their env and logger, which do not pickle), a path a :class:`RunFolderPolicy`."""
    if isinstance(spec, BaseAlgorithm):
        return PolicyPartner(spec.policy)
    if isinstance(spec, os.PathLike) or (isinstance(spec, str) and spec != "random"):
        return RunFolderPolicy(os.fspath(spec))
    return spec


def describe_partner(spec: PartnerSpec) -> str:
    """A short JSON-able description of a partner spec (for run folders)."""
    if isinstance(spec, str):
        return spec if spec == "random" else f"run:{spec}"
    if isinstance(spec, os.PathLike):
        return f"run:{os.fspath(spec)}"
    if isinstance(spec, RunFolderPolicy):
        return f"run:{spec.path}"
    if isinstance(spec, SB3ZipPolicy):
        return f"zip:{spec.path}"
    if isinstance(spec, (BaseAlgorithm, BasePolicy, PolicyPartner)):
        return f"model:{type(spec).__name__}"
    if isinstance(spec, FromEnv):
        spec = spec.factory
    name = getattr(spec, "__qualname__", None) or type(spec).__qualname__
    return f"scripted:{getattr(spec, '__module__', '?')}.{name}"
