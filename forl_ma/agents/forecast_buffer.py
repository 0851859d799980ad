"""Rollout buffers that also carry the Loss-Conditioning targets and masks (eq. 9).

:class:`ForecastRolloutBuffer` extends SB3's ``RolloutBuffer`` (Box observations) and
:class:`ForecastDictRolloutBuffer` SB3's ``DictRolloutBuffer`` (Dict observations, e.g. the FoRL
wrapper's ``obs_layout="dict"``); both build the targets once per rollout from the stored
augmented actions with :func:`~forl_ma.agents.loss_conditioning.forecast_targets`.

:class:`MaskableForecastRolloutBuffer` / :class:`MaskableForecastDictRolloutBuffer` are the same on
sb3-contrib's ``MaskableRolloutBuffer`` / ``MaskableDictRolloutBuffer`` (discrete actions): they
also store each step's action masks (all ones when the env reports none) and say in
``has_masks`` whether any step of the rollout brought masks, so the update applies masks only
then and is otherwise exactly the unmasked one.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
import torch as th
from sb3_contrib.common.maskable.buffers import MaskableDictRolloutBuffer, MaskableRolloutBuffer
from stable_baselines3.common.buffers import DictRolloutBuffer, RolloutBuffer
from stable_baselines3.common.vec_env import VecNormalize

from forl_ma.agents.loss_conditioning import forecast_targets
from forl_ma.forl.layout import ActionLayout

__all__ = [
    "ForecastRolloutBufferSamples",
    "MaskableForecastRolloutBufferSamples",
    "ForecastRolloutBuffer",
    "ForecastDictRolloutBuffer",
    "MaskableForecastRolloutBuffer",
    "MaskableForecastDictRolloutBuffer",
]


class ForecastRolloutBufferSamples(NamedTuple):
    observations: Any  # th.Tensor, or a dict of them
    actions: th.Tensor
    old_values: th.Tensor
    old_log_prob: th.Tensor
    advantages: th.Tensor
    returns: th.Tensor
    forecast_targets: th.Tensor  # (B, L-1) long or (B, L-1, d)
    forecast_mask: th.Tensor  # (B, L-1) bool


class MaskableForecastRolloutBufferSamples(NamedTuple):
    observations: Any  # th.Tensor, or a dict of them
    actions: th.Tensor
    old_values: th.Tensor
    old_log_prob: th.Tensor
    advantages: th.Tensor
    returns: th.Tensor
    action_masks: th.Tensor  # (B, L·n) float 0/1: sb3-contrib's flat per-slot masks
    forecast_targets: th.Tensor
    forecast_mask: th.Tensor


class _ForecastTargets:
    """The forecast-target part shared by both buffers (a mixin before SB3's buffer class)."""

    def __init__(
        self,
        buffer_size,
        observation_space,
        action_space,
        device="auto",
        gae_lambda=1,
        gamma=0.99,
        n_envs=1,
        horizon: int = 1,
    ):
        self.horizon = int(horizon)
        self.layout = ActionLayout.from_augmented(action_space, self.horizon)
        super().__init__(buffer_size, observation_space, action_space, device, gae_lambda, gamma, n_envs)

    def compute_returns_and_advantage(self, last_values: th.Tensor, dones: np.ndarray) -> None:
        super().compute_returns_and_advantage(last_values, dones)
        self.forecast_targets, self.forecast_mask = forecast_targets(self.actions, self.episode_starts, self.layout)

    def get(self, batch_size: int | None = None):
        if not self.generator_ready:
            self.forecast_targets = self.swap_and_flatten(self.forecast_targets)
            self.forecast_mask = self.swap_and_flatten(self.forecast_mask)
        yield from super().get(batch_size)

    def _get_samples(self, batch_inds: np.ndarray, env: VecNormalize | None = None):
        base = super()._get_samples(batch_inds, env)
        samples = (
            MaskableForecastRolloutBufferSamples if hasattr(base, "action_masks") else ForecastRolloutBufferSamples
        )
        return samples(
            **base._asdict(),
            forecast_targets=th.as_tensor(self.forecast_targets[batch_inds], device=self.device),
            forecast_mask=th.as_tensor(self.forecast_mask[batch_inds], device=self.device),
        )


class ForecastRolloutBuffer(_ForecastTargets, RolloutBuffer):
    """SB3 ``RolloutBuffer`` + ``forecast_targets``/``forecast_mask``.

    Args (besides RolloutBuffer's):
        horizon: L of the augmented action space (MultiDiscrete([n]*L) or Box(L·d)).
    Raises:
        ValueError: an action space that is not L slots of one primitive action.
    """


class ForecastDictRolloutBuffer(_ForecastTargets, DictRolloutBuffer):
    """SB3 ``DictRolloutBuffer`` + ``forecast_targets``/``forecast_mask``; arguments as
    :class:`ForecastRolloutBuffer`."""


class _MaskFlag:
    """``has_masks``: whether any ``add`` of this rollout brought action masks."""

    has_masks = False

    def reset(self) -> None:
        self.has_masks = False
        super().reset()  # type: ignore[misc]

    def add(self, *args, action_masks: np.ndarray | None = None, **kwargs) -> None:
        if action_masks is not None:
            self.has_masks = True
        super().add(*args, action_masks=action_masks, **kwargs)  # type: ignore[misc]


class MaskableForecastRolloutBuffer(_MaskFlag, _ForecastTargets, MaskableRolloutBuffer):
    """:class:`ForecastRolloutBuffer` that also stores action masks (sb3-contrib's
    ``MaskableRolloutBuffer``); Discrete / MultiDiscrete actions only."""


class MaskableForecastDictRolloutBuffer(_MaskFlag, _ForecastTargets, MaskableDictRolloutBuffer):
    """:class:`ForecastDictRolloutBuffer` that also stores action masks (sb3-contrib's
    ``MaskableDictRolloutBuffer``); Discrete / MultiDiscrete actions only."""
