"""Loss Conditioning (eq. 9–10) for RLlib's PPO (new API stack): a learner connector that adds
the forecast targets to the train batch and a PPO learner that adds λ · L_forecast to the loss.

* :class:`ForecastTargets` (a learner ``ConnectorV2``) builds, for every agent's episode
  chunk in the train batch, ``forecast_targets`` (L-1,) int64 / (L-1, d) float32 and
  ``forecast_mask`` (L-1,) bool per timestep with the library's
  :func:`~forl_ma.agents.loss_conditioning.forecast_targets`: the target of the k-step
  forecast at t is the action *executed* at t+k in the same episode; a target past the
  chunk's end is masked out, like a target past the SB3 trainer's rollout end. PPO's learner
  appends one bootstrap timestep to each chunk before this connector runs (``LOSS_MASK``
  False there); its targets are masked out too.
* :class:`FoRLPPOTorchLearner` (``PPOTorchLearner.compute_loss_for_module``) adds
  λ · Σ_k β^{k-1} E_t[CE(q_t^{(k)}, A_{t+k})] (discrete) or E_t[‖μ_t^{(k)} − A_{t+k}‖²]
  (continuous) from :func:`~forl_ma.agents.loss_conditioning.forecast_loss` on the same
  distribution the PPO term uses, and logs ``forecast_loss`` and ``forecast_loss_k{k}``.

λ, β and L come from ``config.learners(learner_config_dict={"forl_lc": {...}})`` (what
:func:`~forl_ma.integrations.rllib.config.forl_ppo_config` writes); λ = 0 leaves PPO's loss
unchanged. RLlib's entropy bonus covers all L heads (the SB3 trainer's
``entropy_heads="all"``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from ray.rllib.algorithms.ppo.torch.ppo_torch_learner import PPOTorchLearner
from ray.rllib.connectors.connector_v2 import ConnectorV2
from stable_baselines3.common.distributions import DiagGaussianDistribution, MultiCategoricalDistribution

from forl_ma.agents.loss_conditioning import forecast_loss, forecast_targets
from forl_ma.forl.layout import ActionLayout

__all__ = ["FORL_LC_KEY", "TARGETS", "TARGETS_MASK", "ForecastTargets", "FoRLPPOTorchLearner", "lc_distribution"]

#: train-batch columns
TARGETS, TARGETS_MASK = "forecast_targets", "forecast_mask"
#: key of the LC settings in ``learner_config_dict``
FORL_LC_KEY = "forl_lc"


def episode_targets(actions: np.ndarray, layout: ActionLayout, bootstrap: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """The LC targets of one agent's episode chunk.

    Args:
        actions: the chunk's augmented actions, (T, L) int or (T, L·d) float; with
            ``bootstrap`` the last row is PPO's appended bootstrap step (its targets are masked).
        layout: the agent's action layout.
    Returns:
        (targets (T, L-1) or (T, L-1, d), mask (T, L-1) bool).
    """
    actions = np.asarray(actions)
    real = actions[:-1] if bootstrap else actions
    starts = np.zeros((len(real), 1), dtype=np.float32)
    targets, mask = forecast_targets(real[:, None], starts, layout)
    targets, mask = targets[:, 0], mask[:, 0]
    if bootstrap:
        targets = np.concatenate([targets, np.zeros_like(targets[:1])])
        mask = np.concatenate([mask, np.zeros_like(mask[:1])])
    return targets, mask


class ForecastTargets(ConnectorV2):
    """Learner connector piece: ``forecast_targets`` / ``forecast_mask`` columns (module docstring).

    Args:
        horizon: L of the augmented actions.
        input_observation_space, input_action_space: what RLlib passes to connector builders.
    """

    def __init__(self, input_observation_space=None, input_action_space=None, *, horizon: int, **kwargs):
        super().__init__(input_observation_space, input_action_space, **kwargs)
        self.horizon = int(horizon)
        self._layouts: dict[Any, ActionLayout] = {}

    def _layout(self, rl_module, sa_episode) -> ActionLayout:
        module_id = getattr(sa_episode, "module_id", None)
        layout = self._layouts.get(module_id)
        if layout is None:
            module = rl_module[module_id] if module_id is not None and module_id in rl_module else rl_module
            space = getattr(module, "action_space", None)
            if space is None:  # a MultiRLModule without that id: the first module's space
                space = next(iter(rl_module.values())).action_space
            layout = self._layouts[module_id] = ActionLayout.from_augmented(space, self.horizon)
        return layout

    def __call__(self, *, rl_module, batch, episodes, explore=None, shared_data=None, **kwargs):
        bootstrap = bool((shared_data or {}).get("_added_loss_mask_for_valid_episode_ts", False))
        for sa_episode in self.single_agent_episode_iterator(episodes, agents_that_stepped_only=False):
            n = len(sa_episode)
            if n == 0:
                continue
            layout = self._layout(rl_module, sa_episode)
            targets, mask = episode_targets(sa_episode.get_actions(), layout, bootstrap=bootstrap)
            self.add_n_batch_items(batch, TARGETS, targets, n, sa_episode)
            self.add_n_batch_items(batch, TARGETS_MASK, mask, n, sa_episode)
        return batch


def lc_distribution(dist_inputs: th.Tensor, action_space: spaces.Space):
    """RLlib's action-distribution inputs as the SB3 distribution
    :func:`~forl_ma.agents.loss_conditioning.forecast_loss` reads: per-head logits (B, Σ nvec)
    → ``MultiCategoricalDistribution``; [mean, log_std] (B, 2·L·d) → ``DiagGaussianDistribution``."""
    if isinstance(action_space, spaces.MultiDiscrete):
        return MultiCategoricalDistribution([int(n) for n in action_space.nvec]).proba_distribution(dist_inputs)
    if isinstance(action_space, spaces.Box):
        size = int(np.prod(action_space.shape))
        mean, log_std = dist_inputs[..., :size], dist_inputs[..., size:]
        dist = DiagGaussianDistribution(size)
        dist.distribution = th.distributions.Normal(mean, log_std.exp())
        return dist
    raise TypeError(f"LC needs a FoRL action space (MultiDiscrete or Box), got {action_space}")


class FoRLPPOTorchLearner(PPOTorchLearner):
    """PPO's torch learner + the forecast loss of eq. 9–10 (module docstring)."""

    def compute_loss_for_module(self, *, module_id, config, batch, fwd_out):
        total = super().compute_loss_for_module(module_id=module_id, config=config, batch=batch, fwd_out=fwd_out)
        lc = dict((config.learner_config_dict or {}).get(FORL_LC_KEY) or {})
        lam = float(lc.get("lam", 0.0))
        if lam == 0.0 or TARGETS not in batch:
            return total
        module = self.module[module_id].unwrapped()
        layout = ActionLayout.from_augmented(module.action_space, int(lc["horizon"]))
        dist = lc_distribution(fwd_out["action_dist_inputs"], module.action_space)
        loss, per_k = forecast_loss(dist, batch[TARGETS], batch[TARGETS_MASK].bool(), layout, float(lc["beta"]))
        logged = {"forecast_loss": loss.detach()}
        logged.update({f"forecast_loss_k{k + 1}": v for k, v in enumerate(per_k)})
        self.metrics.log_dict(logged, key=module_id, window=1)
        return total + lam * loss
