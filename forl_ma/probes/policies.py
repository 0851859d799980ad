"""Policies as the probes see them: one small interface for SB3 models, plain callables and
scripted controllers.

A :class:`ProbePolicy` maps a *batch* of observations (what the agent itself receives from the
env it acts in, i.e. the FoRL-augmented observation for a FoRL agent) to a
:class:`PolicyOutput`. ``markov = True`` means the output is a function of the observation only,
so WMU can query it on imagined observations and Q can query it on perturbed ones; a scripted
controller driven by an internal clock (a fixed-time plan) sets ``markov = False`` and those
probes are skipped for it with a reason.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from gymnasium import spaces
from sb3_contrib.common.maskable.distributions import (
    MaskableCategoricalDistribution,
    MaskableMultiCategoricalDistribution,
)
from stable_baselines3.common.distributions import (
    CategoricalDistribution,
    DiagGaussianDistribution,
    MultiCategoricalDistribution,
)

from forl_ma.agents.masking import info_masks

__all__ = [
    "PolicyOutput",
    "ProbePolicy",
    "SB3Policy",
    "CallablePolicy",
    "ControllerPolicy",
    "as_probe_policy",
    "stack_observations",
]


def stack_observations(observations: list) -> np.ndarray | dict[str, np.ndarray]:
    """A batch of single observations in their own shape: arrays → (B, *shape) float32;
    Dict observations → {key: (B, *shape)}."""
    if observations and isinstance(observations[0], dict):
        return {k: np.stack([np.asarray(o[k], dtype=np.float32) for o in observations]) for k in observations[0]}
    return np.stack([np.asarray(o, dtype=np.float32) for o in observations])


@dataclass
class PolicyOutput:
    """Batched output of a policy.

    Attributes:
        actions: what is sent to the env: (B,) int discrete, (B, L) int for a FoRL discrete
            agent (augmented action), (B, d) / (B, L·d) float continuous.
        probs: discrete: (B, n) probabilities of the action (for a FoRL agent (B, L, n), one
            row per head); ``None`` if unknown.
        mean: continuous: (B, d) (or (B, L·d)) mean of the action distribution; else ``None``.
        hidden: (B, H) last hidden layer activations of the actor, or ``None``.
    """

    actions: np.ndarray
    probs: np.ndarray | None = None
    mean: np.ndarray | None = None
    hidden: np.ndarray | None = None


class ProbePolicy:
    """Base class. Subclasses implement :meth:`act`."""

    #: the output depends on the observation only (usable by WMU and the Lipschitz proxy Q)
    markov: bool = True
    #: why ``markov`` is False (shown where WMU / Q are skipped)
    non_markov_reason: str = "internal state/clock"
    name: str = "policy"

    def reset(self, seed: int | None = None) -> None:
        """Called at every episode start (scripted controllers reset their clock here)."""

    def act(self, obs: np.ndarray, infos: list[dict] | None = None) -> PolicyOutput:  # pragma: no cover
        """``obs``: a batch, (B, *shape) as the env gives it or flattened (B, d) (WMU and Q
        query flat observations); ``infos``: the env's info dict of each row's agent from the
        previous reset/step (recording passes them; WMU and Q do not)."""
        raise NotImplementedError


class SB3Policy(ProbePolicy):
    """Wraps a Stable-Baselines3 on-policy model (``PPO`` / ``FoRLPPO``, ``ActorCriticPolicy``).

    One forward pass gives the action (mode if ``deterministic``), the action probabilities and
    the actor's last hidden layer activations
    ``policy.mlp_extractor.forward_actor(policy.extract_features(obs, policy.pi_features_extractor))``.
    Parameter sharing: the same object serves every agent; recording batches the agents.
    A masked model (sb3-contrib's ``MaskablePPO``, the FoRL learners) acts under the
    ``action_mask`` of each row's info (:mod:`forl_ma.agents.masking`), so it never proposes a
    forbidden action and its reported probabilities are the masked ones.
    """

    markov = True

    def __init__(self, model, deterministic: bool = True, name: str = "sb3"):
        import torch  # local: keep `import forl_ma.probes` light

        self._torch = torch
        self.model = model
        self.policy = model.policy
        self.deterministic = deterministic
        self.name = name
        self.policy.set_training_mode(False)

    def act(self, obs: np.ndarray, infos: list[dict] | None = None) -> PolicyOutput:
        th = self._torch
        pol = self.policy
        obs = _as_policy_input(pol.observation_space, obs)
        with th.no_grad():
            obs_t, _ = pol.obs_to_tensor(obs)
            feats = pol.extract_features(obs_t, pol.pi_features_extractor)
            if isinstance(feats, tuple):
                feats = feats[0]
            latent = pol.mlp_extractor.forward_actor(feats)
            dist = pol._get_action_dist_from_latent(latent)
            masks = info_masks(infos, pol.action_space) if hasattr(dist, "apply_masking") else None
            if masks is not None:
                dist.apply_masking(masks)
            actions = dist.get_actions(deterministic=self.deterministic).cpu().numpy()
            probs = mean = None
            if isinstance(dist, (CategoricalDistribution, MaskableCategoricalDistribution)):
                probs = dist.distribution.probs.cpu().numpy()
            elif isinstance(dist, MaskableMultiCategoricalDistribution):
                probs = np.stack([d.probs.cpu().numpy() for d in dist.distributions], axis=1)
            elif isinstance(dist, MultiCategoricalDistribution):
                joint = getattr(dist, "joint", None)  # forl_ma's batched (B, L, n) head
                if joint is not None:
                    probs = joint.probs.cpu().numpy()
                else:
                    probs = np.stack([d.probs.cpu().numpy() for d in dist.distribution], axis=1)
            elif isinstance(dist, DiagGaussianDistribution):
                mean = dist.distribution.mean.cpu().numpy()
            hidden = latent.cpu().numpy().astype(np.float32)
        space = pol.action_space
        if isinstance(space, spaces.Box):
            actions = np.clip(actions, space.low, space.high).astype(np.float32)
            if mean is not None:
                mean = mean.astype(np.float32)
        else:
            actions = actions.astype(np.int64)
        return PolicyOutput(actions=actions, probs=probs, mean=mean, hidden=hidden)


def _as_policy_input(space, obs) -> np.ndarray | dict[str, np.ndarray]:
    """A batch in the shape the policy was trained on: flat rows (B, d) are reshaped to
    (B, *space.shape); for a Dict space with ``"obs"`` and ``"forecast_feedback"`` (the FoRL
    wrapper's ``obs_layout="dict"``) the flat row is the env observation ⊕ feedback; any other
    Dict space is unflattened row by row (gymnasium's order)."""
    if isinstance(obs, dict):
        return {k: np.asarray(v, dtype=np.float32) for k, v in obs.items()}
    obs = np.asarray(obs, dtype=np.float32)
    if isinstance(space, spaces.Dict):
        if set(space.spaces) == {"obs", "forecast_feedback"}:
            inner = space["obs"]
            d = int(spaces.flatdim(inner))
            return {"obs": obs[:, :d].reshape(len(obs), *inner.shape), "forecast_feedback": obs[:, d:]}
        rows = [spaces.unflatten(space, row) for row in obs]
        return {k: np.stack([np.asarray(r[k], dtype=np.float32) for r in rows]) for k in space.spaces}
    shape = tuple(getattr(space, "shape", None) or ())
    if shape and obs.shape[1:] != shape and obs[0].size == int(np.prod(shape)):
        return obs.reshape(len(obs), *shape)
    return obs


class CallablePolicy(ProbePolicy):
    """A policy given as functions of the observation.

    Args:
        fn: ``fn(obs) -> action`` on a single observation (``batched=False``) or
            ``fn(obs_batch) -> actions`` (``batched=True``).
        probs_fn: optional, same calling convention, returns action probabilities (discrete)
            or the action mean (continuous, with ``continuous=True``).
        markov: ``False`` for controllers with internal state (clock); see module doc.
        reset_fn: optional ``reset_fn(seed)`` called at episode start.
    """

    def __init__(
        self,
        fn: Callable,
        probs_fn: Callable | None = None,
        batched: bool = False,
        markov: bool = True,
        continuous: bool = False,
        reset_fn: Callable | None = None,
        name: str = "callable",
        non_markov_reason: str | None = None,
    ):
        self.fn = fn
        self.probs_fn = probs_fn
        self.batched = batched
        self.markov = markov
        self.continuous = continuous
        self.reset_fn = reset_fn
        self.name = name
        if non_markov_reason:
            self.non_markov_reason = non_markov_reason

    def reset(self, seed: int | None = None) -> None:
        if self.reset_fn is not None:
            self.reset_fn(seed)

    def _call(self, f, obs):
        if self.batched:
            return np.asarray(f(obs))
        return np.stack([np.asarray(f(o)) for o in obs])

    def act(self, obs: np.ndarray, infos: list[dict] | None = None) -> PolicyOutput:
        obs = np.asarray(obs)
        actions = self._call(self.fn, obs)
        probs = mean = None
        if self.probs_fn is not None:
            extra = self._call(self.probs_fn, obs).astype(np.float64)
            if self.continuous:
                mean = extra
            else:
                probs = extra
        if self.continuous:
            actions = actions.astype(np.float32)
        else:
            actions = actions.astype(np.int64)
        return PolicyOutput(actions=actions, probs=probs, mean=mean)


class ControllerPolicy(ProbePolicy):
    """A scripted controller with ``act(observation, info) -> int`` and ``reset()`` (the
    ``forl_ma.envs.tsc.controllers`` interface), one object per agent.

    Such controllers read the env's ``info`` (simulation time, lane counts), not only the
    observation, so ``markov`` is ``False``: WMU and Q are skipped for them (there is no
    policy-on-observation callable to query on imagined or perturbed observations).
    """

    markov = False
    non_markov_reason = "a scripted controller acting on the env's info (sim time, lane counts), not on the observation"

    def __init__(self, controller, name: str | None = None):
        self.controller = controller
        self.name = name or type(controller).__name__

    def reset(self, seed: int | None = None) -> None:
        if hasattr(self.controller, "reset"):
            self.controller.reset()

    def act(self, obs: np.ndarray, infos: list[dict] | None = None) -> PolicyOutput:
        if infos is None:
            raise ValueError(f"controller {self.name!r} needs the env's info dicts to act")
        acts = [int(self.controller.act(o, i)) for o, i in zip(np.asarray(obs), infos)]
        return PolicyOutput(actions=np.asarray(acts, dtype=np.int64))


def as_probe_policy(obj, deterministic: bool = True) -> ProbePolicy:
    """Turn an SB3 model, a :class:`ProbePolicy` or a callable ``obs -> action`` into a
    :class:`ProbePolicy`. Scripted controllers that are not functions of the observation should
    be wrapped explicitly with ``CallablePolicy(..., markov=False, reset_fn=...)``."""
    if isinstance(obj, ProbePolicy):
        return obj
    if hasattr(obj, "policy") and hasattr(obj, "predict"):
        return SB3Policy(obj, deterministic=deterministic, name=type(obj).__name__)
    if hasattr(obj, "act") and hasattr(obj, "signal"):  # forl_ma.envs.tsc controller
        return ControllerPolicy(obj)
    if callable(obj):
        return CallablePolicy(obj, name=getattr(obj, "__name__", "callable"))
    raise TypeError(f"cannot use {type(obj).__name__} as a policy: need an SB3 model, a ProbePolicy or a callable")
