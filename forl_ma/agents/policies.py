"""Actor-critic policy for FoRL agents: the base agent's backbone with an L-fold action head.

FoRL reuses the base network and only widens the output layer (paper section 4): L categorical
heads over the same n actions, or L·d Gaussian means. For MultiDiscrete([n]*L) the L heads are
evaluated as one batched ``Categorical`` over logits of shape (B, L, n) instead of SB3's list of
L separate distributions — same maths, one kernel per call, which keeps FoRL's training speed
close to plain PPO's.
"""

from __future__ import annotations

import numpy as np
import torch as th
from gymnasium import spaces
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


class FoRLActorCriticPolicy(ActorCriticPolicy):
    """SB3's ``ActorCriticPolicy`` with the batched multi-categorical head for MultiDiscrete([n]*L)."""

    def _build(self, lr_schedule) -> None:
        space = self.action_space
        if isinstance(space, spaces.MultiDiscrete) and space.nvec.ndim == 1 and np.all(space.nvec == space.nvec[0]):
            self.action_dist = UniformMultiCategoricalDistribution(int(space.nvec[0]), len(space.nvec))
        super()._build(lr_schedule)

    def evaluate_with_distribution(
        self, obs: th.Tensor, actions: th.Tensor, executed_layout: ActionLayout | None = None
    ):
        """``evaluate_actions`` that also returns the distribution (one forward pass for PPO + LC).

        Args:
            obs: observation batch; actions: augmented action batch (B, L) or (B, L·d).
            executed_layout: None gives the joint entropy of all heads (SB3's); the agent's
                layout gives the executed head's only
                (:func:`~forl_ma.agents.loss_conditioning.executed_entropy`).

        Returns:
            values (B, 1), log_prob (B,), entropy (B,), distribution.
        """
        features = self.extract_features(obs)
        if self.share_features_extractor:
            latent_pi, latent_vf = self.mlp_extractor(features)
        else:
            pi_features, vf_features = features
            latent_pi = self.mlp_extractor.forward_actor(pi_features)
            latent_vf = self.mlp_extractor.forward_critic(vf_features)
        distribution = self._get_action_dist_from_latent(latent_pi)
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
