"""FoRL-PPO and FoRL-A2C: SB3's PPO / A2C with the Loss-Conditioning term (paper eq. 9–10).

Both are subclasses: rollouts, GAE, saving/loading and logging are SB3's own. What changes:

- the policy is :class:`~forl_ma.agents.policies.FoRLActorCriticPolicy` (batched L-head output);
- the rollout buffer is :class:`~forl_ma.agents.forecast_buffer.ForecastRolloutBuffer`, which
  carries A_{t+k} targets and masks;
- ``train()`` adds ``lam · L_forecast`` to SB3's loss (marked ``# FoRL`` below; the rest follows
  SB3 2.9's ``PPO.train`` / ``A2C.train`` line by line) and logs ``train/forecast_loss``,
  ``train/forecast_loss_k{k}`` and ``train/entropy_executed`` (entropy of A_t's head only).

RC (eq. 8) lives in the env wrapper (:class:`~forl_ma.agents.FoRLWrapper`), so the paper's
variants are settings: RC = wrapper κ > 0 with ``lam=0``; LC = κ = 0 with ``lam > 0``; RC+LC both.
With ``lam=0`` the update is exactly SB3's.
"""

from __future__ import annotations

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3 import A2C, PPO
from stable_baselines3.common.utils import explained_variance
from torch.nn import functional as F

from forl_ma.agents.forecast_buffer import ForecastRolloutBuffer
from forl_ma.agents.loss_conditioning import executed_entropy, forecast_loss
from forl_ma.agents.policies import FoRLActorCriticPolicy


def infer_horizon(action_space: spaces.Space, horizon: int | None) -> int:
    """L of a FoRL action space: MultiDiscrete's head count, or the given value for a Box."""
    if isinstance(action_space, spaces.MultiDiscrete):
        if horizon is not None and horizon != len(action_space.nvec):
            raise ValueError(f"horizon {horizon} does not match {action_space} ({len(action_space.nvec)} heads)")
        return len(action_space.nvec)
    if isinstance(action_space, spaces.Box) and len(action_space.shape) == 1:
        if horizon is None:
            raise ValueError("horizon is required for a Box action space (Box(L·d) does not reveal L)")
        if action_space.shape[0] % horizon:
            raise ValueError(f"Box of size {action_space.shape[0]} is not divisible into horizon {horizon}")
        return int(horizon)
    raise TypeError(f"FoRL trainers need a MultiDiscrete([n]*L) or Box(L·d) action space, got {action_space}")


#: which heads SB3's entropy bonus (``ent_coef``) covers: ``"all"`` the joint entropy of the L
#: heads (SB3's MultiDiscrete default), ``"executed"`` head 0 only, so the bonus keeps A_t
#: exploring without pushing the forecast heads away from the executed action.
ENTROPY_HEADS = ("all", "executed")


class _ForecastLossMixin:
    """The LC pieces shared by FoRL-PPO and FoRL-A2C."""

    policy_aliases = {"MlpPolicy": FoRLActorCriticPolicy}

    def __init__(self, policy, env, horizon: int | None = None, lam: float = 0.0, beta: float = 1.0,
                 entropy_heads: str = "all", **kwargs):
        self._init_forecast(horizon, lam, beta, entropy_heads, kwargs)
        super().__init__(policy, env, **kwargs)

    def _init_forecast(self, horizon: int | None, lam: float, beta: float, entropy_heads: str, kwargs: dict) -> None:
        if not (lam >= 0 and np.isfinite(lam)):
            raise ValueError(f"lam must be a finite number ≥ 0, got {lam!r}")
        if not (0 < beta <= 1):
            raise ValueError(f"beta must be in (0, 1], got {beta!r}")
        if entropy_heads not in ENTROPY_HEADS:
            raise ValueError(f"entropy_heads must be one of {ENTROPY_HEADS}, got {entropy_heads!r}")
        self.entropy_heads = entropy_heads
        self.lam = float(lam)
        self.forecast_beta = float(beta)
        self.horizon = horizon
        kwargs.setdefault("rollout_buffer_class", ForecastRolloutBuffer)
        kwargs.setdefault("rollout_buffer_kwargs", {})

    def _setup_model(self) -> None:
        self.horizon = infer_horizon(self.action_space, self.horizon)
        self.rollout_buffer_kwargs = {**(self.rollout_buffer_kwargs or {}), "horizon": self.horizon}
        super()._setup_model()

    def _evaluate(self, rollout_data, actions):
        """(values, log_prob, entropy, distribution); the entropy bonus covers the heads that
        ``entropy_heads`` names (computed once, for those heads only)."""
        executed = getattr(self, "entropy_heads", "all") == "executed"
        if hasattr(self.policy, "evaluate_with_distribution"):
            return self.policy.evaluate_with_distribution(rollout_data.observations, actions,
                                                          executed_horizon=self.horizon if executed else None)
        values, log_prob, entropy = self.policy.evaluate_actions(rollout_data.observations, actions)
        distribution = self.policy.get_distribution(rollout_data.observations)
        if executed:
            entropy = executed_entropy(distribution, self.horizon)
        return values, log_prob, entropy, distribution

    def _add_forecast_loss(self, loss: th.Tensor, rollout_data, distribution, stats: dict) -> th.Tensor:
        """Return ``loss + λ · L_forecast`` (eq. 10) for one minibatch; collect logging stats."""
        if not stats["entropy_executed"]:  # entropy of the executed head, logged from one minibatch
            with th.no_grad():
                stats["entropy_executed"].append(executed_entropy(distribution, self.horizon).mean().item())
        if self.lam == 0 or self.horizon == 1:
            return loss
        lc, per_k = forecast_loss(
            distribution, rollout_data.forecast_targets, rollout_data.forecast_mask, self.horizon, self.forecast_beta
        )
        stats["forecast_loss"].append(lc.item())
        stats["per_k"].append(per_k)
        return loss + self.lam * lc

    def _log_forecast(self, stats: dict) -> None:
        self.logger.record("train/entropy_executed", float(np.mean(stats["entropy_executed"])))  # first minibatch
        if stats["forecast_loss"]:
            self.logger.record("train/forecast_loss", float(np.mean(stats["forecast_loss"])))
            for k, v in enumerate(th.stack(stats["per_k"]).mean(dim=0).tolist(), start=1):
                self.logger.record(f"train/forecast_loss_k{k}", v)


def _new_stats() -> dict:
    return {"entropy_executed": [], "forecast_loss": [], "per_k": []}


class FoRLPPO(_ForecastLossMixin, PPO):
    """PPO with FoRL's Loss Conditioning.

    Args:
        policy, env, **kwargs: as for SB3's ``PPO`` (``env`` has FoRL action spaces, e.g. a
            :class:`~forl_ma.agents.vec_env.ParallelVecEnv` over a ``FoRLWrapper``).
        horizon: L; inferred from a MultiDiscrete action space, required for a Box.
        lam: λ ≥ 0, weight of the forecast loss (eq. 10); 0 gives plain PPO updates.
        beta: β ∈ (0, 1], decay over forecast distance inside the loss (eq. 9).
        entropy_heads: ``"all"`` (default) or ``"executed"``, the heads the entropy bonus covers.
    """

    def train(self) -> None:
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)
        clip_range = self.clip_range(self._current_progress_remaining)
        if self.clip_range_vf is not None:
            clip_range_vf = self.clip_range_vf(self._current_progress_remaining)

        entropy_losses, pg_losses, value_losses, clip_fractions = [], [], [], []
        stats = _new_stats()  # FoRL
        continue_training = True
        for epoch in range(self.n_epochs):
            approx_kl_divs = []
            for rollout_data in self.rollout_buffer.get(self.batch_size):
                actions = rollout_data.actions
                values, log_prob, entropy, distribution = self._evaluate(rollout_data, actions)  # FoRL
                values = values.flatten()
                advantages = rollout_data.advantages
                if self.normalize_advantage and len(advantages) > 1:
                    advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)

                ratio = th.exp(log_prob - rollout_data.old_log_prob)
                policy_loss_1 = advantages * ratio
                policy_loss_2 = advantages * th.clamp(ratio, 1 - clip_range, 1 + clip_range)
                policy_loss = -th.min(policy_loss_1, policy_loss_2).mean()
                pg_losses.append(policy_loss.item())
                clip_fractions.append(th.mean((th.abs(ratio - 1) > clip_range).float()).item())

                if self.clip_range_vf is None:
                    values_pred = values
                else:
                    values_pred = rollout_data.old_values + th.clamp(
                        values - rollout_data.old_values, -clip_range_vf, clip_range_vf
                    )
                value_loss = F.mse_loss(rollout_data.returns, values_pred)
                value_losses.append(value_loss.item())

                entropy_loss = -th.mean(-log_prob) if entropy is None else -th.mean(entropy)
                entropy_losses.append(entropy_loss.item())

                loss = policy_loss + self.ent_coef * entropy_loss + self.vf_coef * value_loss
                loss = self._add_forecast_loss(loss, rollout_data, distribution, stats)  # FoRL: eq. 10

                with th.no_grad():
                    log_ratio = log_prob - rollout_data.old_log_prob
                    approx_kl_div = th.mean((th.exp(log_ratio) - 1) - log_ratio).cpu().numpy()
                    approx_kl_divs.append(approx_kl_div)
                if self.target_kl is not None and approx_kl_div > 1.5 * self.target_kl:
                    continue_training = False
                    if self.verbose >= 1:
                        print(f"Early stopping at step {epoch} due to reaching max kl: {approx_kl_div:.2f}")
                    break

                self.policy.optimizer.zero_grad()
                loss.backward()
                th.nn.utils.clip_grad_norm_(self.policy.parameters(), self.max_grad_norm)
                self.policy.optimizer.step()

            self._n_updates += 1
            if not continue_training:
                break

        explained_var = explained_variance(self.rollout_buffer.values.flatten(), self.rollout_buffer.returns.flatten())
        self.logger.record("train/entropy_loss", np.mean(entropy_losses))
        self.logger.record("train/policy_gradient_loss", np.mean(pg_losses))
        self.logger.record("train/value_loss", np.mean(value_losses))
        self.logger.record("train/approx_kl", np.mean(approx_kl_divs))
        self.logger.record("train/clip_fraction", np.mean(clip_fractions))
        self.logger.record("train/loss", loss.item())
        self.logger.record("train/explained_variance", explained_var)
        if hasattr(self.policy, "log_std"):
            self.logger.record("train/std", th.exp(self.policy.log_std).mean().item())
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/clip_range", clip_range)
        if self.clip_range_vf is not None:
            self.logger.record("train/clip_range_vf", clip_range_vf)
        self._log_forecast(stats)


class FoRLA2C(_ForecastLossMixin, A2C):
    """A2C with FoRL's Loss Conditioning (paper appendix E); arguments as :class:`FoRLPPO`."""

    def train(self) -> None:
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)
        stats = _new_stats()  # FoRL
        for rollout_data in self.rollout_buffer.get(batch_size=None):
            values, log_prob, entropy, distribution = self._evaluate(rollout_data, rollout_data.actions)  # FoRL
            values = values.flatten()
            advantages = rollout_data.advantages
            if self.normalize_advantage:
                advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
            policy_loss = -(advantages * log_prob).mean()
            value_loss = F.mse_loss(rollout_data.returns, values)
            entropy_loss = -th.mean(-log_prob) if entropy is None else -th.mean(entropy)
            loss = policy_loss + self.ent_coef * entropy_loss + self.vf_coef * value_loss
            loss = self._add_forecast_loss(loss, rollout_data, distribution, stats)  # FoRL: eq. 10
            self.policy.optimizer.zero_grad()
            loss.backward()
            th.nn.utils.clip_grad_norm_(self.policy.parameters(), self.max_grad_norm)
            self.policy.optimizer.step()

        explained_var = explained_variance(self.rollout_buffer.values.flatten(), self.rollout_buffer.returns.flatten())
        self._n_updates += 1
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/explained_variance", explained_var)
        self.logger.record("train/entropy_loss", entropy_loss.item())
        self.logger.record("train/policy_loss", policy_loss.item())
        self.logger.record("train/value_loss", value_loss.item())
        if hasattr(self.policy, "log_std"):
            self.logger.record("train/std", th.exp(self.policy.log_std).mean().item())
        self._log_forecast(stats)
