"""ExFoRL (paper section 4.3): FoRL's announcements, but made by a separate forecasting network.

The env side is FoRL's own: the :class:`~forl_ma.forl.FoRLWrapper` splits the augmented action
(A_t, Â_{t+1}, …, Â_{t+L−1}) (eq. 4), feeds the L−1 forecasts back into the next observation
(eq. 7), charges the RC term of eq. 8 (κ is ExFoRL's α: the weight of keeping to the external
forecasts) and keeps the IF(h) ledger, so IF(h) of ExFoRL and FoRL are computed by the same code.

The learner side differs (:class:`ExFoRLPolicy`): A_t comes from the RL policy (its actor MLP
and SB3's action net, head 0), Â_{t+1…t+L−1} from a *parallel* forecaster MLP with its own
parameters that sees the same observation S̃_t. The forecaster is trained only by the
Loss-Conditioning term (eq. 10: CE / MSE towards the policy's executed future actions
A_{t+k} of the same rollout, weight λ); the PPO ratio, the entropy bonus and hence the RL
gradient cover A_t alone. So forecasting is outsourced, the policy still sees the forecasts
and is rewarded for following them, and no gradient passes between the two networks.
Forecasts are the forecaster's most likely actions (mode / mean), not samples.

Use it through ``RunConfig.method = "exforl"`` (the learner is FoRLPPO / FoRLA2C with this
policy) or directly: ``FoRLPPO(ExFoRLPolicy, venv, lam=1.0, policy_kwargs={"horizon": L})``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.distributions import DiagGaussianDistribution, sum_independent_dims
from stable_baselines3.common.policies import ActorCriticPolicy
from torch import nn
from torch.distributions import Categorical, Normal

from forl_ma.agents.policies import FoRLActorCriticPolicy, UniformMultiCategoricalDistribution
from forl_ma.forl.layout import ActionLayout

__all__ = ["ExFoRLPolicy", "ExternalForecastCategorical", "ExternalForecastGaussian"]


class ExternalForecastCategorical(UniformMultiCategoricalDistribution):
    """L categoricals over n actions: head 0 is the policy's action, heads 1..L−1 the forecaster's.

    ``log_prob`` and ``entropy`` cover head 0 only (the RL objective); ``sample`` draws A_t
    and announces the forecaster's most likely actions; ``mode`` is every head's argmax.
    """

    def proba_distribution_net(self, latent_dim: int) -> nn.Module:
        """The policy's action net: logits of A_t only (B, n)."""
        return nn.Linear(latent_dim, self.n)

    def proba_distribution_parts(self, executed_logits: th.Tensor, forecast_logits: th.Tensor):
        """Set the distribution from (B, n) policy logits and (B, (L−1)·n) forecaster logits."""
        logits = th.cat([executed_logits.unsqueeze(1), forecast_logits.view(-1, self.horizon - 1, self.n)], dim=1)
        self.joint = Categorical(logits=logits, validate_args=False)
        return self

    def log_prob(self, actions: th.Tensor) -> th.Tensor:
        return self.joint.log_prob(actions.long())[:, 0]

    def entropy(self) -> th.Tensor:
        return self.joint.entropy()[:, 0]

    def sample(self) -> th.Tensor:
        out = th.argmax(self.joint.logits, dim=-1)
        out[:, 0] = Categorical(logits=self.joint.logits[:, 0], validate_args=False).sample()
        return out


class ExternalForecastGaussian(DiagGaussianDistribution):
    """Gaussian over L·d: the first d entries are the policy's action, the rest the forecaster's
    means. ``log_prob`` / ``entropy`` cover the first d; ``sample`` samples only those."""

    def __init__(self, dim: int, horizon: int):
        super().__init__(dim * horizon)
        self.dim = dim
        self.horizon = horizon

    def proba_distribution_net(self, latent_dim: int, log_std_init: float = 0.0):
        """The policy's mean net (B, d) and its log standard deviation (d,)."""
        return nn.Linear(latent_dim, self.dim), nn.Parameter(th.ones(self.dim) * log_std_init, requires_grad=True)

    def proba_distribution_parts(self, executed_mean: th.Tensor, forecast_mean: th.Tensor, log_std: th.Tensor):
        """Set the distribution from the policy's (B, d) mean, the forecaster's (B, (L−1)·d)."""
        mean = th.cat([executed_mean, forecast_mean], dim=-1)
        std = th.ones_like(mean) * log_std.exp().repeat(self.horizon)
        self.distribution = Normal(mean, std)
        return self

    def log_prob(self, actions: th.Tensor) -> th.Tensor:
        return sum_independent_dims(self.distribution.log_prob(actions)[..., : self.dim])

    def entropy(self) -> th.Tensor:
        return sum_independent_dims(self.distribution.entropy()[..., : self.dim])

    def sample(self) -> th.Tensor:
        mean = self.distribution.mean
        return th.cat([self.distribution.rsample()[..., : self.dim], mean[..., self.dim :]], dim=-1)


class ExFoRLPolicy(FoRLActorCriticPolicy):
    """SB3's actor-critic for A_t and V, plus a separate forecaster MLP for Â_{t+1…t+L−1}.

    Args:
        *args, **kwargs: as SB3's ``ActorCriticPolicy`` (observation space: FoRL's S̃_t; action
            space: the augmented MultiDiscrete([n]*L) or Box(L·d)).
        horizon: L; required for a Box action space (Box(L·d) does not reveal L).
        forecaster_arch: hidden layer sizes of the forecaster MLP.
    Raises:
        ValueError: L < 2 (nothing to forecast) or an action space that is not FoRL's.
    """

    def __init__(self, *args: Any, horizon: int | None = None, forecaster_arch: tuple[int, ...] = (256, 256), **kwargs):
        self.horizon = horizon
        self.forecaster_arch = tuple(forecaster_arch)
        super().__init__(*args, **kwargs)

    def _build(self, lr_schedule) -> None:
        space = self.action_space
        horizon = len(space.nvec) if isinstance(space, spaces.MultiDiscrete) else self.horizon
        if horizon is None:
            raise ValueError("ExFoRLPolicy needs horizon=L for a Box action space (policy_kwargs={'horizon': L})")
        self.layout = ActionLayout.from_augmented(space, int(horizon))
        self.horizon = self.layout.horizon
        if self.horizon < 2:
            raise ValueError(f"ExFoRL needs a horizon L ≥ 2 (L = {self.horizon} has no forecasts)")
        width = self.features_dim
        layers: list[nn.Module] = []
        for h in self.forecaster_arch:
            layers += [nn.Linear(width, h), nn.Tanh()]
            width = h
        layers.append(nn.Linear(width, self.layout.feedback_size))
        self.forecaster = nn.Sequential(*layers)  # built before the optimiser, which takes all parameters
        if self.layout.discrete:
            self.action_dist = ExternalForecastCategorical(self.layout.size, self.horizon)
        else:
            self.action_dist = ExternalForecastGaussian(self.layout.size, self.horizon)
        ActorCriticPolicy._build(self, lr_schedule)  # not FoRLActorCriticPolicy's: it would replace action_dist

    def _get_constructor_parameters(self) -> dict[str, Any]:
        return {
            **super()._get_constructor_parameters(),
            "horizon": self.horizon,
            "forecaster_arch": self.forecaster_arch,
        }

    # ------------------------------------------------------------------ forward passes
    # Every SB3 path (forward, evaluate_actions, predict, FoRLPPO's evaluate_with_distribution,
    # the probes) extracts features before it turns the actor's latent into a distribution; the
    # forecaster needs those features, so extract_features keeps the last batch's for
    # _get_action_dist_from_latent.
    def extract_features(self, obs, features_extractor=None):
        features = super().extract_features(obs, features_extractor)
        self._pi_features = features[0] if isinstance(features, tuple) else features
        return features

    def _get_action_dist_from_latent(self, latent_pi: th.Tensor):
        features = getattr(self, "_pi_features", None)
        if features is None or features.shape[0] != latent_pi.shape[0]:
            raise RuntimeError("ExFoRLPolicy: extract_features must run on the same batch before the distribution")
        executed = self.action_net(latent_pi)
        forecast = self.forecaster(features.detach())  # features of a learned extractor stay the policy's
        if isinstance(self.action_dist, ExternalForecastGaussian):
            return self.action_dist.proba_distribution_parts(executed, forecast, self.log_std)
        return self.action_dist.proba_distribution_parts(executed, forecast)

    def get_distribution(self, obs, action_masks=None):
        """The joint distribution of ``obs`` (policy head and forecaster heads).

        Raises:
            ValueError: ``action_masks`` given: ExFoRL's distributions are not maskable yet.
        """
        if action_masks is not None:
            raise ValueError(
                "ExFoRL does not honour action masks yet (its joint distribution is not maskable); "
                "on an env with action masks use a FoRL method or PPO"
            )
        features = self.extract_features(obs)
        pi_features = features[0] if isinstance(features, tuple) else features
        return self._get_action_dist_from_latent(self.mlp_extractor.forward_actor(pi_features))

    def forecast(self, obs: np.ndarray) -> np.ndarray:
        """The forecaster's announced Â_{t+1…t+L−1} for a batch of observations: (B, L−1) ints
        or (B, L−1, d) floats."""
        with th.no_grad():
            dist = self.get_distribution(self.obs_to_tensor(obs)[0])
            full = dist.mode().cpu().numpy()
        return np.asarray(self.layout.forecasts(full))
