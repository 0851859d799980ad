"""Actor-critic policy for FoRL agents: the base agent's backbone with an L-fold action head.

FoRL reuses the base network and only widens the output layer (paper section 4): L categorical
heads over the same n actions, or L·d Gaussian means. For MultiDiscrete([n]*L) the L heads are
evaluated as one batched ``Categorical`` over logits of shape (B, L, n) instead of SB3's list of
L separate distributions — same maths, one kernel per call, which keeps FoRL's training speed
close to plain PPO's.

Action masks (sb3-contrib's convention, :mod:`forl_ma.agents.masking`): ``forward``,
``evaluate_with_distribution``, ``get_distribution`` and ``predict`` take ``action_masks``, a
flat 0/1 row of L·n entries per observation (slot k's n entries at ``k·n``); a masked entry's
logit becomes -1e8 (probability 0, no entropy), as in sb3-contrib's ``MaskableCategorical``.
Without masks every call is exactly the unmasked one. Box actions are never masked.
"""

from __future__ import annotations

import numpy as np
import torch as th
from gymnasium import spaces
from sb3_contrib.common.maskable.distributions import MaybeMasks
from stable_baselines3.common.distributions import MultiCategoricalDistribution
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.torch_layers import CombinedExtractor, NatureCNN
from torch.distributions import Categorical

from forl_ma.agents.loss_conditioning import executed_entropy
from forl_ma.forl.layout import ActionLayout


class UniformMultiCategoricalDistribution(MultiCategoricalDistribution):
    """L independent categoricals over the same n choices, evaluated as one batched Categorical."""

    def __init__(self, n: int, horizon: int):
        super().__init__([n] * horizon)
        self.n = n
        self.horizon = horizon
        self.joint: Categorical | None = None

    @property
    def distribution(self) -> list[Categorical]:  # SB3 compatibility: one Categorical per head
        if self.joint is None:
            return []
        return [Categorical(logits=self.joint.logits[:, k], validate_args=False) for k in range(self.horizon)]

    @distribution.setter
    def distribution(self, value) -> None:  # base __init__ assigns None
        pass

    def proba_distribution(self, action_logits: th.Tensor) -> UniformMultiCategoricalDistribution:
        self.joint = Categorical(logits=action_logits.view(-1, self.horizon, self.n), validate_args=False)
        return self

    def log_prob(self, actions: th.Tensor) -> th.Tensor:
        return self.joint.log_prob(actions.long()).sum(dim=1)

    def entropy(self) -> th.Tensor:
        return self.joint.entropy().sum(dim=1)

    def sample(self) -> th.Tensor:
        return self.joint.sample()

    def mode(self) -> th.Tensor:
        return th.argmax(self.joint.logits, dim=-1)

    def apply_masking(self, masks: MaybeMasks) -> None:
        """Forbid the masked choices: ``masks`` (B, L·n) or (L·n,), 0/1 or bool (sb3-contrib's
        ``MaskableDistribution.apply_masking``); ``None`` leaves the distribution as it is."""
        if masks is None:
            return
        logits = self.joint.logits
        allowed = th.as_tensor(masks, dtype=th.bool, device=logits.device).reshape(logits.shape)
        masked = th.where(allowed, logits, th.tensor(_MASKED_LOGIT, dtype=logits.dtype, device=logits.device))
        self.joint = Categorical(logits=masked, validate_args=False)


#: logit of a masked choice (sb3-contrib's MaskableCategorical uses the same)
_MASKED_LOGIT = -1e8


def _check_maskable(distribution, masks) -> None:
    if masks is not None and not hasattr(distribution, "apply_masking"):
        raise ValueError(
            f"action masks given, but {type(distribution).__name__} cannot be masked (only the discrete FoRL "
            "head, MultiDiscrete([n]*L), is; Box actions are never masked)"
        )


class FoRLActorCriticPolicy(ActorCriticPolicy):
    """SB3's ``ActorCriticPolicy`` with the batched multi-categorical head for MultiDiscrete([n]*L)."""

    def _build(self, lr_schedule) -> None:
        space = self.action_space
        if isinstance(space, spaces.MultiDiscrete) and space.nvec.ndim == 1 and np.all(space.nvec == space.nvec[0]):
            self.action_dist = UniformMultiCategoricalDistribution(int(space.nvec[0]), len(space.nvec))
        super()._build(lr_schedule)

    #: masks for the next ``_predict`` (set by :meth:`predict` for its one call)
    _predict_masks: MaybeMasks = None

    def _latents(self, obs: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        """(latent_pi, latent_vf) of ``obs`` (SB3's ``forward`` / ``evaluate_actions`` prelude)."""
        features = self.extract_features(obs)
        if self.share_features_extractor:
            return self.mlp_extractor(features)
        pi_features, vf_features = features
        return self.mlp_extractor.forward_actor(pi_features), self.mlp_extractor.forward_critic(vf_features)

    def forward(self, obs: th.Tensor, deterministic: bool = False, action_masks: MaybeMasks = None):
        """SB3's ``forward`` (action, value, log-prob); with ``action_masks`` sampled from the
        masked distribution (sb3-contrib's ``MaskableActorCriticPolicy.forward``)."""
        if action_masks is None:
            return super().forward(obs, deterministic)
        latent_pi, latent_vf = self._latents(obs)
        values = self.value_net(latent_vf)
        distribution = self._get_action_dist_from_latent(latent_pi)
        _check_maskable(distribution, action_masks)
        distribution.apply_masking(action_masks)
        actions = distribution.get_actions(deterministic=deterministic)
        log_prob = distribution.log_prob(actions)
        return actions.reshape((-1, *self.action_space.shape)), values, log_prob

    def get_distribution(self, obs, action_masks: MaybeMasks = None):
        """SB3's ``get_distribution``, masked when ``action_masks`` is given."""
        distribution = super().get_distribution(obs)
        if action_masks is not None:
            _check_maskable(distribution, action_masks)
            distribution.apply_masking(action_masks)
        return distribution

    def _predict(self, observation, deterministic: bool = False) -> th.Tensor:
        return self.get_distribution(observation, self._predict_masks).get_actions(deterministic=deterministic)

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = False, action_masks=None):
        """SB3's ``predict``; ``action_masks`` (one flat row per observation) as sb3-contrib's."""
        self._predict_masks = action_masks
        try:
            return super().predict(observation, state, episode_start, deterministic)
        finally:
            self._predict_masks = None

    def evaluate_with_distribution(
        self,
        obs: th.Tensor,
        actions: th.Tensor,
        executed_layout: ActionLayout | None = None,
        action_masks: MaybeMasks = None,
    ):
        """``evaluate_actions`` that also returns the distribution (one forward pass for PPO + LC).

        Args:
            obs: observation batch; actions: augmented action batch (B, L) or (B, L·d).
            executed_layout: None gives the joint entropy of all heads (SB3's); the agent's
                layout gives the executed head's only
                (:func:`~forl_ma.agents.loss_conditioning.executed_entropy`).
            action_masks: the rollout's masks (B, L·n), or None (unmasked).

        Returns:
            values (B, 1), log_prob (B,), entropy (B,), distribution.
        """
        latent_pi, latent_vf = self._latents(obs)
        distribution = self._get_action_dist_from_latent(latent_pi)
        if action_masks is not None:
            _check_maskable(distribution, action_masks)
            distribution.apply_masking(action_masks)
        log_prob = distribution.log_prob(actions)
        values = self.value_net(latent_vf)
        if executed_layout is not None:
            return values, log_prob, executed_entropy(distribution, executed_layout), distribution
        return values, log_prob, distribution.entropy(), distribution


class FoRLActorCriticCnnPolicy(FoRLActorCriticPolicy):
    """:class:`FoRLActorCriticPolicy` on SB3's NatureCNN (image observations), as SB3's CnnPolicy."""

    def __init__(self, *args, features_extractor_class=NatureCNN, **kwargs):
        super().__init__(*args, features_extractor_class=features_extractor_class, **kwargs)


class FoRLMultiInputPolicy(FoRLActorCriticPolicy):
    """:class:`FoRLActorCriticPolicy` on SB3's CombinedExtractor (Dict observations, e.g. the
    wrapper's ``obs_layout="dict"``), as SB3's MultiInputPolicy."""

    def __init__(self, *args, features_extractor_class=CombinedExtractor, **kwargs):
        super().__init__(*args, features_extractor_class=features_extractor_class, **kwargs)


#: SB3 policy names → the FoRL policies (batched L-head output), for the trainers' policy_aliases
FORL_POLICY_ALIASES = {
    "MlpPolicy": FoRLActorCriticPolicy,
    "CnnPolicy": FoRLActorCriticCnnPolicy,
    "MultiInputPolicy": FoRLMultiInputPolicy,
}
