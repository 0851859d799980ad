"""FoRL-PPO and FoRL-A2C: SB3's PPO / A2C with the Loss-Conditioning term (paper eq. 9–10).

Both are subclasses: rollouts, GAE, saving/loading and logging are SB3's own. What changes:

- the policy is :class:`~forl_ma.agents.policies.FoRLActorCriticPolicy` (batched L-head output;
  ``"CnnPolicy"`` / ``"MultiInputPolicy"`` get the same head on SB3's image / Dict extractors);
- the rollout buffer is :class:`~forl_ma.agents.forecast_buffer.ForecastRolloutBuffer` (or its
  Dict-observation twin), which carries A_{t+k} targets and masks;
- ``train()`` is SB3 2.9's ``PPO.train`` / ``A2C.train`` copied verbatim with the FoRL
  insertions between ``# --- FoRL: … ---`` and ``# --- end FoRL ---`` comments; an SB3 line a
  FoRL insertion replaces stays below it as ``# SB3: <line>``. ``tests/test_sb3_copy.py``
  checks that removing the insertions (and uncommenting the ``# SB3:`` lines) gives SB3's
  installed source, and that λ = 0 updates are bit-identical to SB3's. The insertions add
  ``lam · L_forecast`` to the loss, apply ``entropy_heads`` and log ``train/forecast_loss``,
  ``train/forecast_loss_k{k}`` and ``train/entropy_executed`` (entropy of A_t's head only).

Action masks (an env that forbids actions, e.g. a traffic light during its yellow or before
``min_green``; :mod:`forl_ma.agents.masking`): with discrete actions the rollout buffer is
sb3-contrib's maskable one, and when the vec env answers ``action_masks`` (sb3-contrib's
``is_masking_supported``) the rollout is collected by sb3-contrib's
``MaskablePPO.collect_rollouts`` (borrowed as a function, not copied): each step samples from
the masked distribution and stores the masks; the update then evaluates log-probabilities and
entropies under the same masks. Only the executed slot A_t is ever masked: the FoRL wrapper
gives the forecast slots all ones, so the forecast heads, the forecast loss (eq. 9) and the
announcements stay unmasked. Without masks (or with Box actions, which are never masked)
rollouts and updates are exactly SB3's. Why not subclass ``MaskablePPO``: it supports no Box
actions (FoRL's continuous eq. 6), has no A2C, and its ``train`` is not SB3's PPO's (so the
unmasked update would change); reusing its rollout loop and buffers keeps both.

RC (eq. 8) lives in the env wrapper (:class:`~forl_ma.forl.FoRLWrapper`), so the paper's
variants are settings: RC = wrapper κ > 0 without LC; LC = κ = 0 with λ > 0; RC+LC both.
The SB3 version is pinned in pyproject (``stable-baselines3>=2.9,<2.10``) because of the copy.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from sb3_contrib import MaskablePPO
from sb3_contrib.common.maskable.utils import is_masking_supported
from stable_baselines3 import A2C, PPO
from stable_baselines3.common.utils import explained_variance
from torch.nn import functional as F

from forl_ma.agents.forecast_buffer import (
    ForecastDictRolloutBuffer,
    ForecastRolloutBuffer,
    MaskableForecastDictRolloutBuffer,
    MaskableForecastRolloutBuffer,
)
from forl_ma.agents.loss_conditioning import executed_entropy, forecast_loss
from forl_ma.agents.policies import FORL_POLICY_ALIASES
from forl_ma.forl.layout import ActionLayout
from forl_ma.forl.spec import ENTROPY_HEADS, ForecastSpec, LossConditioningSpec

__all__ = ["FoRLPPO", "FoRLA2C", "ENTROPY_HEADS", "NO_LOSS_CONDITIONING", "infer_horizon"]

#: the learner without Loss Conditioning: λ = 0 (plain SB3 updates), SB3's entropy bonus
NO_LOSS_CONDITIONING = LossConditioningSpec(lam=0.0, entropy_heads="all")


def infer_horizon(action_space: spaces.Space, horizon: int | None, env_horizon: int | None = None) -> int:
    """L of a FoRL action space, checked against what the trainer was told and the env's L.

    Args:
        action_space: MultiDiscrete([n]*L) or Box(L·d).
        horizon: the trainer's ``horizon`` argument (required for a Box: Box(L·d) does not reveal L).
        env_horizon: L of the env's FoRL wrapper when the env can tell (None otherwise).
    Raises:
        ValueError: ``horizon`` disagreeing with the env's L or with the action space
            (MultiDiscrete: L slots; Box: length L·d with L-periodic bounds).
        TypeError: another action space.
    """
    if horizon is not None and env_horizon is not None and int(horizon) != int(env_horizon):
        raise ValueError(f"horizon={horizon} disagrees with the env's FoRL wrapper (L={env_horizon})")
    if isinstance(action_space, spaces.MultiDiscrete):
        L = len(action_space.nvec)
        if horizon is not None and horizon != L:
            raise ValueError(
                f"horizon={horizon} disagrees with the env's augmented action space {action_space} "
                f"(MultiDiscrete has L={L} slots)"
            )
        return L
    if isinstance(action_space, spaces.Box) and len(action_space.shape) == 1:
        horizon = horizon if horizon is not None else env_horizon
        if horizon is None:
            raise ValueError("horizon is required for a Box action space (Box(L·d) does not reveal L)")
        size = action_space.shape[0]
        if size % horizon:
            raise ValueError(
                f"horizon={horizon} disagrees with the env's augmented action space {action_space}: "
                f"its length {size} is not L·d for L={horizon}"
            )
        d = size // horizon
        for name, bound in (("low", action_space.low), ("high", action_space.high)):
            rows = bound.reshape(horizon, d)
            if not np.array_equal(rows, np.broadcast_to(rows[0], rows.shape)):
                raise ValueError(
                    f"horizon={horizon} disagrees with the env's augmented action space {action_space}: "
                    f"its {name} bounds are not L tiles of one primitive action (eq. 6)"
                )
        return int(horizon)
    raise TypeError(f"FoRL trainers need a MultiDiscrete([n]*L) or Box(L·d) action space, got {action_space}")


def _env_forecast_spec(env: Any) -> ForecastSpec | None:
    """The ForecastSpec of the FoRL wrapper behind a VecEnv, when the VecEnv can tell."""
    get_attr = getattr(env, "get_attr", None)
    if get_attr is None:
        return None
    try:
        value = get_attr("forecast_spec", indices=[0])[0]
    except Exception:  # a VecEnv (SuperSuit, SB3 wrappers) that cannot answer: nothing to check against
        return None
    return value if isinstance(value, ForecastSpec) else None


class _ForecastLossMixin:
    """The LC pieces shared by FoRL-PPO and FoRL-A2C.

    Args:
        policy, env, **kwargs: as for SB3's PPO / A2C.
        horizon: L; inferred from a MultiDiscrete action space or the env's FoRL wrapper,
            required for a Box otherwise; an error when it disagrees with either.
        lc: the Loss-Conditioning settings (λ, entropy heads); default: no LC (λ = 0).
        lam, entropy_heads: LossConditioningSpec fields, as a shortcut for ``lc`` (the spec's
            defaults fill in a field not given).
        beta: β of eq. 9; default the env's ForecastSpec β (or ForecastSpec's default).
    """

    def __init__(
        self,
        policy,
        env,
        horizon: int | None = None,
        lc: LossConditioningSpec | None = None,
        beta: float | None = None,
        **kwargs,
    ):
        lc_fields = {k: kwargs.pop(k) for k in ("lam", "entropy_heads") if k in kwargs}
        if lc is not None and lc_fields:
            raise TypeError(f"give either lc or its fields, not both (got lc and {sorted(lc_fields)})")
        if lc is None:
            lc = LossConditioningSpec(**lc_fields) if lc_fields else NO_LOSS_CONDITIONING
        if not isinstance(lc, LossConditioningSpec):
            raise TypeError(f"lc must be a LossConditioningSpec, got {type(lc).__name__}")
        if isinstance(horizon, bool) or (
            horizon is not None and (not isinstance(horizon, (int, np.integer)) or horizon < 1)
        ):
            raise ValueError(f"horizon must be an integer ≥ 1, got {horizon!r}")
        env_spec = _env_forecast_spec(env)
        if beta is None:
            beta = env_spec.beta if env_spec is not None else ForecastSpec.beta
        if not (isinstance(beta, (int, float)) and 0 < beta <= 1):
            raise ValueError(f"beta must be in (0, 1], got {beta!r}")
        self.lam = lc.lam
        self.entropy_heads = lc.entropy_heads
        self.forecast_beta = float(beta)
        self.horizon = None if horizon is None else int(horizon)
        self._env_horizon = env_spec.horizon if env_spec is not None else None
        self._default_buffer = "rollout_buffer_class" not in kwargs
        kwargs.setdefault("rollout_buffer_kwargs", {})
        super().__init__(policy, env, **kwargs)

    @property
    def loss_spec(self) -> LossConditioningSpec:
        """The current LC settings as a LossConditioningSpec."""
        return LossConditioningSpec(lam=self.lam, entropy_heads=self.entropy_heads)

    def _setup_model(self) -> None:
        self.horizon = infer_horizon(self.action_space, self.horizon, getattr(self, "_env_horizon", None))
        self.layout = ActionLayout.from_augmented(self.action_space, self.horizon)
        if getattr(self, "_default_buffer", True):
            dict_obs = isinstance(self.observation_space, spaces.Dict)
            if self.layout.discrete:  # stores masks (all ones without them); same samples otherwise
                self.rollout_buffer_class = (
                    MaskableForecastDictRolloutBuffer if dict_obs else MaskableForecastRolloutBuffer
                )
            else:
                self.rollout_buffer_class = ForecastDictRolloutBuffer if dict_obs else ForecastRolloutBuffer
        if issubclass(self.rollout_buffer_class, _FORECAST_BUFFERS):
            self.rollout_buffer_kwargs = {**(self.rollout_buffer_kwargs or {}), "horizon": self.horizon}
        super()._setup_model()

    def collect_rollouts(self, env, callback, rollout_buffer, n_rollout_steps: int) -> bool:
        """SB3's rollout loop, or sb3-contrib's masked one (``MaskablePPO.collect_rollouts``) when
        the buffer stores masks and ``env`` answers ``action_masks``."""
        if getattr(rollout_buffer, "has_masks", None) is not None and _answers_masks(env):
            return MaskablePPO.collect_rollouts(self, env, callback, rollout_buffer, n_rollout_steps)  # type: ignore[arg-type]
        return super().collect_rollouts(env, callback, rollout_buffer, n_rollout_steps)  # type: ignore[misc]

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = False, action_masks=None):
        """SB3's ``predict``; ``action_masks`` (one flat row of L·n per observation, see
        :mod:`forl_ma.agents.masking`) forbid choices as in sb3-contrib's ``MaskablePPO.predict``."""
        if action_masks is None:
            return super().predict(observation, state, episode_start, deterministic)  # type: ignore[misc]
        return self.policy.predict(observation, state, episode_start, deterministic, action_masks=action_masks)

    def _evaluate(self, rollout_data, actions):
        """(values, log_prob, entropy, distribution); the entropy bonus covers the heads that
        ``entropy_heads`` names (computed once, for those heads only); under the rollout's
        action masks when it had any."""
        executed = self.entropy_heads == "executed"
        masks = rollout_data.action_masks if getattr(self.rollout_buffer, "has_masks", False) else None
        if hasattr(self.policy, "evaluate_with_distribution"):
            return self.policy.evaluate_with_distribution(
                rollout_data.observations,
                actions,
                executed_layout=self.layout if executed else None,
                action_masks=masks,
            )
        values, log_prob, entropy = self.policy.evaluate_actions(rollout_data.observations, actions)
        distribution = self.policy.get_distribution(rollout_data.observations)
        if executed:
            entropy = executed_entropy(distribution, self.layout)
        return values, log_prob, entropy, distribution

    def _add_forecast_loss(self, loss: th.Tensor, rollout_data, distribution, stats: dict) -> th.Tensor:
        """Return ``loss + λ · L_forecast`` (eq. 10) for one minibatch; collect logging stats."""
        if not stats["entropy_executed"]:  # entropy of the executed head, logged from one minibatch
            with th.no_grad():
                stats["entropy_executed"].append(executed_entropy(distribution, self.layout).mean().item())
        if self.lam == 0 or self.horizon == 1:
            return loss
        lc, per_k = forecast_loss(
            distribution, rollout_data.forecast_targets, rollout_data.forecast_mask, self.layout, self.forecast_beta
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


def _answers_masks(env) -> bool:
    """sb3-contrib's ``is_masking_supported``; False for a vec env that cannot answer ``has_attr``
    (SuperSuit's ``ConcatVecEnv`` has none)."""
    try:
        return is_masking_supported(env)
    except AttributeError:
        return False


_FORECAST_BUFFERS = (
    ForecastRolloutBuffer,
    ForecastDictRolloutBuffer,
    MaskableForecastRolloutBuffer,
    MaskableForecastDictRolloutBuffer,
)


def _new_stats() -> dict:
    return {"entropy_executed": [], "forecast_loss": [], "per_k": []}


class FoRLPPO(_ForecastLossMixin, PPO):
    """PPO with FoRL's Loss Conditioning; arguments as :class:`_ForecastLossMixin` and SB3's PPO.

    ``FoRLPPO("MlpPolicy", venv, horizon=5, lc=LossConditioningSpec(lam=0.5))``; without ``lc``
    (or ``lam``) the update is exactly SB3's.
    """

    policy_aliases = {**PPO.policy_aliases, **FORL_POLICY_ALIASES}

    def train(self) -> None:
        """
        Update policy using the currently gathered rollout buffer.
        """
        # Switch to train mode (this affects batch norm / dropout)
        self.policy.set_training_mode(True)
        # Update optimizer learning rate
        self._update_learning_rate(self.policy.optimizer)
        # Compute current clip range
        clip_range = self.clip_range(self._current_progress_remaining)  # type: ignore[operator]
        # Optional: clip range for the value function
        if self.clip_range_vf is not None:
            clip_range_vf = self.clip_range_vf(self._current_progress_remaining)  # type: ignore[operator]

        entropy_losses = []
        pg_losses, value_losses = [], []
        clip_fractions = []
        # --- FoRL: per-update forecast statistics ---
        stats = _new_stats()
        # --- end FoRL ---

        continue_training = True
        # train for n_epochs epochs
        for epoch in range(self.n_epochs):
            approx_kl_divs = []
            # Do a complete pass on the rollout buffer
            for rollout_data in self.rollout_buffer.get(self.batch_size):
                actions = rollout_data.actions
                if isinstance(self.action_space, spaces.Discrete):
                    # Convert discrete action from float to long
                    actions = rollout_data.actions.long().flatten()

                # --- FoRL: one forward pass also gives the distribution (eq. 10) and the entropy_heads entropy;
                # replaces the SB3 line below ---
                values, log_prob, entropy, distribution = self._evaluate(rollout_data, actions)
                # --- end FoRL ---
                # SB3: values, log_prob, entropy = self.policy.evaluate_actions(rollout_data.observations, actions)
                values = values.flatten()
                # Normalize advantage
                advantages = rollout_data.advantages
                # Normalization does not make sense if mini batchsize == 1, see GH issue #325
                if self.normalize_advantage and len(advantages) > 1:
                    advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)

                # ratio between old and new policy, should be one at the first iteration
                ratio = th.exp(log_prob - rollout_data.old_log_prob)

                # clipped surrogate loss
                policy_loss_1 = advantages * ratio
                policy_loss_2 = advantages * th.clamp(ratio, 1 - clip_range, 1 + clip_range)
                policy_loss = -th.min(policy_loss_1, policy_loss_2).mean()

                # Logging
                pg_losses.append(policy_loss.item())
                clip_fraction = th.mean((th.abs(ratio - 1) > clip_range).float()).item()
                clip_fractions.append(clip_fraction)

                if self.clip_range_vf is None:
                    # No clipping
                    values_pred = values
                else:
                    # Clip the difference between old and new value
                    # NOTE: this depends on the reward scaling
                    values_pred = rollout_data.old_values + th.clamp(
                        values - rollout_data.old_values, -clip_range_vf, clip_range_vf
                    )
                # Value loss using the TD(gae_lambda) target
                value_loss = F.mse_loss(rollout_data.returns, values_pred)
                value_losses.append(value_loss.item())

                # Entropy loss favor exploration
                if entropy is None:
                    # Approximate entropy when no analytical form
                    entropy_loss = -th.mean(-log_prob)
                else:
                    entropy_loss = -th.mean(entropy)

                entropy_losses.append(entropy_loss.item())

                loss = policy_loss + self.ent_coef * entropy_loss + self.vf_coef * value_loss
                # --- FoRL: + λ · L_forecast (eq. 10) ---
                loss = self._add_forecast_loss(loss, rollout_data, distribution, stats)
                # --- end FoRL ---

                # Calculate approximate form of reverse KL Divergence for early stopping
                # see issue #417: https://github.com/DLR-RM/stable-baselines3/issues/417
                # and discussion in PR #419: https://github.com/DLR-RM/stable-baselines3/pull/419
                # and Schulman blog: http://joschu.net/blog/kl-approx.html
                with th.no_grad():
                    log_ratio = log_prob - rollout_data.old_log_prob
                    approx_kl_div = th.mean((th.exp(log_ratio) - 1) - log_ratio).cpu().numpy()
                    approx_kl_divs.append(approx_kl_div)

                if self.target_kl is not None and approx_kl_div > 1.5 * self.target_kl:
                    continue_training = False
                    if self.verbose >= 1:
                        print(f"Early stopping at step {epoch} due to reaching max kl: {approx_kl_div:.2f}")
                    break

                # Optimization step
                self.policy.optimizer.zero_grad()
                loss.backward()
                # Clip grad norm
                th.nn.utils.clip_grad_norm_(self.policy.parameters(), self.max_grad_norm)
                self.policy.optimizer.step()

            self._n_updates += 1
            if not continue_training:
                break

        explained_var = explained_variance(self.rollout_buffer.values.flatten(), self.rollout_buffer.returns.flatten())

        # Logs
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

        # --- FoRL: forecast-loss and executed-head entropy logs ---
        self._log_forecast(stats)
        # --- end FoRL ---


class FoRLA2C(_ForecastLossMixin, A2C):
    """A2C with FoRL's Loss Conditioning (paper appendix E); arguments as :class:`FoRLPPO`."""

    policy_aliases = {**A2C.policy_aliases, **FORL_POLICY_ALIASES}

    def train(self) -> None:
        """
        Update policy using the currently gathered
        rollout buffer (one gradient step over whole data).
        """
        # Switch to train mode (this affects batch norm / dropout)
        self.policy.set_training_mode(True)

        # Update optimizer learning rate
        self._update_learning_rate(self.policy.optimizer)
        # --- FoRL: per-update forecast statistics ---
        stats = _new_stats()
        # --- end FoRL ---

        # This will only loop once (get all data in one go)
        for rollout_data in self.rollout_buffer.get(batch_size=None):
            actions = rollout_data.actions
            if isinstance(self.action_space, spaces.Discrete):
                # Convert discrete action from float to long
                actions = actions.long().flatten()

            # --- FoRL: one forward pass also gives the distribution (eq. 10) and the entropy_heads entropy;
            # replaces the SB3 line below ---
            values, log_prob, entropy, distribution = self._evaluate(rollout_data, actions)
            # --- end FoRL ---
            # SB3: values, log_prob, entropy = self.policy.evaluate_actions(rollout_data.observations, actions)
            values = values.flatten()

            # Normalize advantage (not present in the original implementation)
            advantages = rollout_data.advantages
            if self.normalize_advantage:
                advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)

            # Policy gradient loss
            policy_loss = -(advantages * log_prob).mean()

            # Value loss using the TD(gae_lambda) target
            value_loss = F.mse_loss(rollout_data.returns, values)

            # Entropy loss favor exploration
            if entropy is None:
                # Approximate entropy when no analytical form
                entropy_loss = -th.mean(-log_prob)
            else:
                entropy_loss = -th.mean(entropy)

            loss = policy_loss + self.ent_coef * entropy_loss + self.vf_coef * value_loss
            # --- FoRL: + λ · L_forecast (eq. 10) ---
            loss = self._add_forecast_loss(loss, rollout_data, distribution, stats)
            # --- end FoRL ---

            # Optimization step
            self.policy.optimizer.zero_grad()
            loss.backward()

            # Clip grad norm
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

        # --- FoRL: forecast-loss and executed-head entropy logs ---
        self._log_forecast(stats)
        # --- end FoRL ---
