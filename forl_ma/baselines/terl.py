"""TERL (You et al. 2025; paper appendix D): a predictability bonus from an online action predictor.

Each transition's reward becomes r*_t = r_env_t + α · log q_ψ(a_t | z_t, z_{t+1}, a_{t−1})
(paper section 2), where q_ψ is an MLP trained online, from a replay buffer, to maximise that
log-likelihood of the policy's own actions.

The encoding z (the paper's "latent vectors of consecutive states"): z_t is the flattened
observation standardised with running mean and standard deviation over every observation seen
so far (clipped to ±10), and q_ψ's first hidden layer is the learned encoder, trained with q_ψ's
likelihood. a_{t−1} is one-hot (discrete) or the raw action (continuous), zeros at an
episode's first step. q_ψ is a categorical over the n actions (discrete) or a diagonal Gaussian
with predicted mean and log standard deviation (continuous; log q is then a log density).

:class:`TERLRewardVecEnv` is an SB3 ``VecEnvWrapper``: it sits between the learner and the
vectorised env in training only (evaluation runs the policy on the plain env). It reports
``infos[i]["r_env"]`` (the env's reward) and ``infos[i]["r_pred"]`` (the α·log q bonus), so the
run's metrics show both parts as for FoRL. The predictor is not part of a checkpoint: a resumed
run starts a fresh one.
"""

from __future__ import annotations

import math

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.running_mean_std import RunningMeanStd
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvWrapper
from torch import nn

from forl_ma.baselines.spec import TERLSpec

__all__ = ["TERLPredictor", "TERLRewardVecEnv", "terl_reward"]

#: bounds of the Gaussian predictor's log standard deviation
LOG_STD_MIN, LOG_STD_MAX = -5.0, 2.0
#: standardised observations are clipped to ± this
Z_CLIP = 10.0


def terl_reward(r_env: np.ndarray, log_q: np.ndarray, alpha: float) -> np.ndarray:
    """TERL's shaped reward r* = r_env + α · log q(a_t | z_t, z_{t+1}, a_{t−1}) (paper section 2).

    Args:
        r_env: env rewards, shape (N,).
        log_q: the predictor's log-likelihood of each executed action, shape (N,) [nats].
        alpha: α ≥ 0.
    Returns:
        shape (N,) float32.
    """
    return (np.asarray(r_env, dtype=np.float64) + alpha * np.asarray(log_q, dtype=np.float64)).astype(np.float32)


class TERLPredictor(nn.Module):
    """q_ψ(a_t | z_t, z_{t+1}, a_{t−1}): an MLP over the concatenated inputs.

    Args:
        obs_dim: D, size of one z.
        action_space: the agent's primitive ``Discrete(n)`` or flat ``Box(d)``.
        hidden: hidden layer sizes (paper: 256, 256).
    Raises:
        TypeError: another action space.
    """

    def __init__(self, obs_dim: int, action_space: spaces.Space, hidden: tuple[int, ...] = (256, 256)):
        super().__init__()
        if isinstance(action_space, spaces.Discrete):
            self.discrete, self.action_size = True, int(action_space.n)
            out = self.action_size
        elif isinstance(action_space, spaces.Box) and len(action_space.shape) == 1:
            self.discrete, self.action_size = False, int(action_space.shape[0])
            out = 2 * self.action_size
        else:
            raise TypeError(f"TERL needs a Discrete or flat Box action space, got {action_space}")
        layers: list[nn.Module] = []
        width = 2 * obs_dim + self.action_size
        for h in hidden:
            layers += [nn.Linear(width, h), nn.ReLU()]
            width = h
        layers.append(nn.Linear(width, out))
        self.net = nn.Sequential(*layers)

    def encode_action(self, actions: th.Tensor) -> th.Tensor:
        """Actions (B,) ints or (B, d) → the a_{t−1} input: one-hot (B, n) or (B, d) floats."""
        if self.discrete:
            return nn.functional.one_hot(actions.long().reshape(-1), self.action_size).float()
        return actions.float().reshape(len(actions), self.action_size)

    def log_prob(self, z: th.Tensor, z_next: th.Tensor, prev_action: th.Tensor, action: th.Tensor) -> th.Tensor:
        """log q(a_t | z_t, z_{t+1}, a_{t−1}), shape (B,) [nats].

        Args:
            z, z_next: (B, D). prev_action: (B, n) or (B, d), the encoded a_{t−1} (zeros at an
                episode's first step). action: (B,) ints or (B, d) floats.
        """
        out = self.net(th.cat([z, z_next, prev_action], dim=-1))
        if self.discrete:
            return th.log_softmax(out, dim=-1).gather(-1, action.long().reshape(-1, 1)).squeeze(-1)
        mean, log_std = out.chunk(2, dim=-1)
        log_std = log_std.clamp(LOG_STD_MIN, LOG_STD_MAX)
        a = action.float().reshape(mean.shape)
        per_dim = -0.5 * ((a - mean) / log_std.exp()) ** 2 - log_std - 0.5 * math.log(2 * math.pi)
        return per_dim.sum(dim=-1)


class TERLRewardVecEnv(VecEnvWrapper):
    """Shape a VecEnv's rewards with TERL's α·log q bonus and train q online.

    Args:
        venv: the training VecEnv (one slot per agent and env copy; dead slots are left as they are).
        spec: α and the predictor's settings (:class:`~forl_ma.baselines.spec.TERLSpec`).
        seed: seeds the predictor's initialisation and minibatch sampling.
    Raises:
        TypeError: an action space other than Discrete or a flat Box.
    """

    def __init__(self, venv: VecEnv, spec: TERLSpec | None = None, seed: int = 0):
        super().__init__(venv)
        self.spec = spec if spec is not None else TERLSpec()
        if not isinstance(self.spec, TERLSpec):
            raise TypeError(f"spec must be a TERLSpec, got {type(self.spec).__name__}")
        self.obs_dim = int(spaces.flatdim(venv.observation_space))
        with th.random.fork_rng():  # seeded initialisation without touching the learner's RNG
            th.manual_seed(int(seed))
            self.predictor = TERLPredictor(self.obs_dim, venv.action_space, self.spec.predictor_arch)
        self.optimizer = th.optim.Adam(self.predictor.parameters(), lr=self.spec.predictor_lr)
        self._rng = np.random.default_rng(seed)
        self.obs_rms = RunningMeanStd(shape=(self.obs_dim,))
        a_width = self.predictor.action_size
        cap = self.spec.predictor_buffer
        self._buf = {
            "obs": np.zeros((cap, self.obs_dim), np.float32),
            "next_obs": np.zeros((cap, self.obs_dim), np.float32),
            "prev": np.zeros((cap, a_width), np.float32),
            "action": np.zeros((cap,) if self.predictor.discrete else (cap, a_width), np.float32),
        }
        self._size = self._pos = 0
        self.num_timesteps = 0
        self._since_update = 0
        #: mean predictor loss (−log q) of the last update; None before the first
        self.last_loss: float | None = None
        self._last_obs: np.ndarray | None = None
        self._prev = np.zeros((self.num_envs, a_width), np.float32)
        self._actions: np.ndarray | None = None

    # ------------------------------------------------------------------ VecEnv
    def reset(self) -> np.ndarray:
        obs = self.venv.reset()
        self._last_obs = self._flat(obs)
        self.obs_rms.update(self._last_obs)
        self._prev[:] = 0.0
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)
        self.venv.step_async(actions)

    def step_wait(self):
        obs, rewards, dones, infos = self.venv.step_wait()
        if self._last_obs is None or self._actions is None:
            raise RuntimeError("TERLRewardVecEnv: reset() and step_async() must come before step_wait()")
        actions, self._actions = self._actions, None
        flat = self._flat(obs)
        next_obs = flat.copy()
        for i, info in enumerate(infos):
            if dones[i] and "terminal_observation" in info:
                next_obs[i] = np.asarray(info["terminal_observation"], dtype=np.float32).reshape(-1)
        live = np.array([not info.get("dead", False) for info in infos], dtype=bool)
        a_enc = self.predictor.encode_action(th.as_tensor(actions)).numpy()
        log_q = self.log_likelihood(self._last_obs, next_obs, self._prev, actions)
        shaped = np.where(live, terl_reward(rewards, log_q, self.spec.alpha), rewards).astype(np.float32)
        for i, info in enumerate(infos):
            if live[i]:
                info.setdefault("r_env", float(rewards[i]))
                info["r_pred"] = float(shaped[i] - rewards[i])
        self._store(self._last_obs[live], next_obs[live], self._prev[live], np.asarray(actions)[live])
        self.obs_rms.update(np.concatenate([next_obs, flat[dones]]) if dones.any() else next_obs)
        self._prev = np.where(dones[:, None], 0.0, a_enc).astype(np.float32)
        self._last_obs = flat
        self.num_timesteps += self.num_envs
        self._since_update += self.num_envs
        if self._since_update >= self.spec.predictor_every:
            self._since_update = 0
            self.update_predictor()
        return obs, shaped, dones, infos

    # ------------------------------------------------------------------ predictor
    def z(self, obs: np.ndarray) -> th.Tensor:
        """The encoding z of flat observations (N, D): standardised with the running statistics."""
        z = (obs - self.obs_rms.mean) / np.sqrt(self.obs_rms.var + 1e-8)
        return th.as_tensor(np.clip(z, -Z_CLIP, Z_CLIP), dtype=th.float32)

    def log_likelihood(self, obs, next_obs, prev_actions, actions) -> np.ndarray:
        """log q(a_t | z_t, z_{t+1}, a_{t−1}) of a batch under the current predictor, (N,) [nats].

        Args:
            obs, next_obs: flat observations (N, D). prev_actions: encoded a_{t−1} (N, n or d).
            actions: a_t, (N,) ints or (N, d).
        """
        with th.no_grad():
            return (
                self.predictor.log_prob(
                    self.z(obs), self.z(next_obs), th.as_tensor(prev_actions, dtype=th.float32), th.as_tensor(actions)
                )
                .numpy()
                .astype(np.float64)
            )

    def update_predictor(self) -> float | None:
        """``predictor_epochs`` epochs of ``predictor_every / predictor_batch`` minibatches from
        the replay buffer, maximising log q. Returns the mean loss (−log q), None when empty."""
        if self._size == 0:
            return None
        batch = self.spec.predictor_batch
        per_epoch = max(1, math.ceil(self.spec.predictor_every / batch))
        losses = []
        for _ in range(self.spec.predictor_epochs * per_epoch):
            idx = self._rng.integers(0, self._size, size=min(batch, self._size))
            b = {k: v[idx] for k, v in self._buf.items()}
            logp = self.predictor.log_prob(
                self.z(b["obs"]), self.z(b["next_obs"]), th.as_tensor(b["prev"]), th.as_tensor(b["action"])
            )
            loss = -logp.mean()
            self.optimizer.zero_grad()
            loss.backward()
            self.optimizer.step()
            losses.append(loss.item())
        self.last_loss = float(np.mean(losses))
        return self.last_loss

    def _store(self, obs, next_obs, prev, actions) -> None:
        cap = self.spec.predictor_buffer
        for k in range(len(obs)):
            p = self._pos
            self._buf["obs"][p] = obs[k]
            self._buf["next_obs"][p] = next_obs[k]
            self._buf["prev"][p] = prev[k]
            self._buf["action"][p] = actions[k]
            self._pos = (p + 1) % cap
            self._size = min(self._size + 1, cap)

    def _flat(self, obs: np.ndarray) -> np.ndarray:
        return np.asarray(obs, dtype=np.float32).reshape(self.num_envs, -1)
