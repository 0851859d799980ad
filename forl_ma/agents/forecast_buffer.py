"""Rollout buffer that also carries the Loss-Conditioning targets and masks (eq. 9)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.vec_env import VecNormalize

from forl_ma.agents.loss_conditioning import forecast_targets


class ForecastRolloutBufferSamples(NamedTuple):
    observations: th.Tensor
    actions: th.Tensor
    old_values: th.Tensor
    old_log_prob: th.Tensor
    advantages: th.Tensor
    returns: th.Tensor
    forecast_targets: th.Tensor  # (B, L-1) long or (B, L-1, d)
    forecast_mask: th.Tensor  # (B, L-1) bool


class ForecastRolloutBuffer(RolloutBuffer):
    """SB3 ``RolloutBuffer`` + ``forecast_targets``/``forecast_mask`` built once per rollout.

    Args (besides RolloutBuffer's):
        horizon: L of the augmented action space (MultiDiscrete([n]*L) or Box(L·d)).
    """

    def __init__(self, buffer_size, observation_space, action_space, device="auto", gae_lambda=1, gamma=0.99, n_envs=1, horizon: int = 1):
        self.horizon = int(horizon)
        self.discrete = isinstance(action_space, spaces.MultiDiscrete)
        if self.discrete:
            if len(action_space.nvec) != self.horizon:
                raise ValueError(f"MultiDiscrete with {len(action_space.nvec)} heads does not match horizon {horizon}")
            self.action_size, self.low, self.high = 1, None, None
        elif isinstance(action_space, spaces.Box) and action_space.shape[0] % self.horizon == 0:
            self.action_size = action_space.shape[0] // self.horizon
            self.low = action_space.low[: self.action_size]
            self.high = action_space.high[: self.action_size]
        else:
            raise ValueError(f"action space {action_space} is not a FoRL space with horizon {horizon}")
        super().__init__(buffer_size, observation_space, action_space, device, gae_lambda, gamma, n_envs)

    def compute_returns_and_advantage(self, last_values: th.Tensor, dones: np.ndarray) -> None:
        super().compute_returns_and_advantage(last_values, dones)
        self.forecast_targets, self.forecast_mask = forecast_targets(
            self.actions, self.episode_starts, self.horizon, self.action_size, self.discrete, self.low, self.high
        )

    def get(self, batch_size: int | None = None):
        if not self.generator_ready:
            self.forecast_targets = self.swap_and_flatten(self.forecast_targets)
            self.forecast_mask = self.swap_and_flatten(self.forecast_mask)
        yield from super().get(batch_size)

    def _get_samples(self, batch_inds: np.ndarray, env: VecNormalize | None = None) -> ForecastRolloutBufferSamples:
        base = super()._get_samples(batch_inds, env)
        return ForecastRolloutBufferSamples(
            *base,
            forecast_targets=th.as_tensor(self.forecast_targets[batch_inds], device=self.device),
            forecast_mask=th.as_tensor(self.forecast_mask[batch_inds], device=self.device),
        )
