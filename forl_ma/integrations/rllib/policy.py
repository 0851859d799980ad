"""RLlib policies for the library's probes and evaluation: save a checkpoint with its env, load
it, act with its RLModule.

* :func:`save_checkpoint` writes ``algo.save_to_path(path)`` plus ``forl_rllib.json`` (the env
  spec and method: what a probe needs to rebuild the env without unpickling RLlib's config);
* :func:`load_checkpoint` reads the RLModules back (RLlib checkpoints are pickles: refused
  unless ``trust_pickle``, like an SB3 ``.zip``);
* :class:`RLModulePolicy` is a :class:`~forl_ma.probes.policies.ProbePolicy`: one
  ``forward_inference`` pass per batch gives the actions (per-head mode when
  ``deterministic``), the per-head probabilities (B, L, n) or the mean, and the actor
  encoder's output as ``hidden``; a masked module acts under the masks of the rows' infos
  (:func:`~forl_ma.agents.masking.info_masks`);
* :func:`probe_parts` is what ``forl-ma probe`` calls for a checkpoint folder.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces

from forl_ma.agents.masking import info_masks, mask_size
from forl_ma.envs.spec import EnvSpec, build_env
from forl_ma.integrations.rllib.env import MASK_KEY, OBS_KEY, SHARED_POLICY, env_spec_of
from forl_ma.probes.policies import PolicyOutput, ProbePolicy
from forl_ma.runs.checkpoint import UntrustedPickleError
from forl_ma.utils import write_json_atomic

__all__ = ["META_FILE", "RLModulePolicy", "is_rllib_checkpoint", "load_checkpoint", "probe_parts", "save_checkpoint"]

#: what :func:`save_checkpoint` adds to RLlib's checkpoint folder
META_FILE = "forl_rllib.json"
_MODULES = Path("learner_group") / "learner" / "rl_module"


def is_rllib_checkpoint(path: str | Path) -> bool:
    """Whether ``path`` is an RLlib (new API stack) algorithm checkpoint folder."""
    path = Path(path)
    return path.is_dir() and (path / _MODULES).is_dir()


def save_checkpoint(algo: Any, path: str | Path) -> Path:
    """``algo.save_to_path(path)`` and ``forl_rllib.json`` (env spec, method, module ids)."""

    path = Path(path).absolute()
    algo.save_to_path(str(path))
    config = algo.config
    spec = env_spec_of(config.env_config)
    meta = {
        "env_spec": spec.to_dict(),
        "method": getattr(config, "forl_method", None),
        "modules": sorted(p.name for p in (path / _MODULES).iterdir() if p.is_dir()),
    }
    json.dumps(meta)  # a callable env that is not importable fails here, before anything is written
    write_json_atomic(path / META_FILE, meta)
    return path


def load_checkpoint(path: str | Path, trust_pickle: bool = False) -> tuple[dict | None, dict[str, Any]]:
    """The RLModules of an RLlib checkpoint and its ``forl_rllib.json`` (None if absent).

    Raises:
        FileNotFoundError: not an RLlib checkpoint folder.
        UntrustedPickleError: without ``trust_pickle`` (reading RLlib's files unpickles them).
    """

    path = Path(path)
    if not is_rllib_checkpoint(path):
        raise FileNotFoundError(f"{path} is not an RLlib checkpoint (no {_MODULES}/)")
    if not trust_pickle:
        raise UntrustedPickleError(
            f"{path} is an RLlib checkpoint, which can only be read by unpickling it; pass --trust-pickle "
            "(trust_pickle=True) if you trust its source"
        )
    from ray.rllib.core.rl_module.rl_module import RLModule

    folders = sorted(p for p in (path / _MODULES).iterdir() if p.is_dir())
    modules = {p.name: RLModule.from_checkpoint(str(p.absolute())) for p in folders}
    meta_file = path / META_FILE
    meta = json.loads(meta_file.read_text()) if meta_file.exists() else None
    return meta, modules


class RLModulePolicy(ProbePolicy):
    """An RLlib RLModule (PPO's default or action-masking module) as a probe policy.

    Args:
        module: the RLModule (put in eval mode here).
        deterministic: act with each head's mode (else sample).
    """

    markov = True

    def __init__(self, module: Any, deterministic: bool = True, name: str = "rllib"):
        self.module = module
        self.deterministic = deterministic
        self.name = name
        module.eval()
        obs_space = getattr(module, "observation_space_with_mask", None) or module.observation_space
        self.masked = isinstance(obs_space, spaces.Dict) and MASK_KEY in obs_space.spaces
        self.obs_space = obs_space[OBS_KEY] if self.masked else obs_space
        self.action_space = module.action_space

    def act(self, obs: np.ndarray, infos: list[dict] | None = None) -> PolicyOutput:
        x = np.asarray(obs, dtype=np.float32)
        shape = tuple(self.obs_space.shape or ())
        if shape and x.shape[1:] != shape:
            x = x.reshape(len(x), *shape)
        obs_t = th.as_tensor(x)
        batch_obs: Any = obs_t
        if self.masked:
            masks = info_masks(infos, self.action_space)
            if masks is None:
                masks = np.ones((len(x), int(mask_size(self.action_space) or 0)), dtype=bool)
            batch_obs = {MASK_KEY: th.as_tensor(masks.astype(np.float32)), OBS_KEY: obs_t}
        with th.no_grad():
            out = self.module.forward_inference({"obs": batch_obs})
            logits = out["action_dist_inputs"]
            hidden = _actor_features(self.module, obs_t)
        return _output(logits, self.action_space, self.deterministic, hidden)


def _actor_features(module: Any, obs_t: th.Tensor) -> np.ndarray | None:
    """The actor encoder's output (B, H) of PPO's default module, or None for other modules."""
    encoder = getattr(module, "encoder", None)
    if encoder is None:
        return None
    try:
        enc = encoder({"obs": obs_t})["encoder_out"]
    except Exception:  # a custom module without the default encoder's interface
        return None
    if isinstance(enc, dict):
        enc = enc.get("actor", next(iter(enc.values())))
    return enc.cpu().numpy().astype(np.float32)


def _output(logits: th.Tensor, space: spaces.Space, deterministic: bool, hidden) -> PolicyOutput:
    if isinstance(space, (spaces.Discrete, spaces.MultiDiscrete)):
        sizes = [int(space.n)] if isinstance(space, spaces.Discrete) else [int(n) for n in space.nvec]
        heads = th.split(logits, sizes, dim=-1)
        probs = [th.softmax(h, dim=-1) for h in heads]
        if deterministic:
            acts = [p.argmax(dim=-1) for p in probs]
        else:
            acts = [th.distributions.Categorical(probs=p).sample() for p in probs]
        actions = th.stack(acts, dim=-1).numpy().astype(np.int64)
        if isinstance(space, spaces.Discrete):
            return PolicyOutput(actions=actions[:, 0], probs=probs[0].numpy(), hidden=hidden)
        stacked = np.stack([p.numpy() for p in probs], axis=1) if len(set(sizes)) == 1 else None
        return PolicyOutput(actions=actions, probs=stacked, hidden=hidden)
    if isinstance(space, spaces.Box):
        d = int(np.prod(space.shape))
        mean, log_std = logits[:, :d], logits[:, d:]
        drawn = mean if deterministic else th.normal(mean, log_std.exp())
        actions = np.clip(drawn.numpy(), space.low.reshape(-1), space.high.reshape(-1)).astype(np.float32)
        return PolicyOutput(actions=actions, mean=mean.numpy().astype(np.float32), hidden=hidden)
    raise TypeError(f"RLModulePolicy cannot act in {space}")


def _policy_for(agent: str, modules: dict[str, RLModulePolicy]) -> RLModulePolicy:
    for key in (agent, SHARED_POLICY, "default_policy"):
        if key in modules:
            return modules[key]
    return next(iter(modules.values()))


def probe_parts(
    path: str | Path,
    env_name: str | None = None,
    env_kwargs: dict | None = None,
    deterministic: bool = True,
    trust_pickle: bool = False,
) -> tuple[Any, dict[str, ProbePolicy], dict]:
    """(env, {agent: policy}, info) for ``forl-ma probe`` on an RLlib checkpoint folder: the env
    is the library's own (``build_env`` of the checkpoint's env spec, ``env_kwargs`` merged).

    Raises:
        ValueError: a checkpoint without ``forl_rllib.json`` (save it with :func:`save_checkpoint`),
            or ``env_name`` other than the one it was trained on.
    """
    meta, modules = load_checkpoint(path, trust_pickle=trust_pickle)
    if meta is None:
        raise ValueError(
            f"{path} has no {META_FILE}: save RLlib checkpoints with forl_ma.integrations.rllib.save_checkpoint "
            "so the probe can rebuild their env"
        )
    spec: EnvSpec = env_spec_of({"env_spec": meta["env_spec"]})
    if env_name is not None and env_name != spec.label:
        raise ValueError(f"checkpoint {path} was trained on {spec.label!r}, not {env_name!r}")
    env = build_env(spec.replace(kwargs=dict(env_kwargs or {})))
    name = Path(path).name
    pols = {m: RLModulePolicy(mod, deterministic=deterministic, name=f"{name}:{m}") for m, mod in modules.items()}
    policies = {a: _policy_for(a, pols) for a in env.possible_agents}
    info = {"kind": "rllib", "path": str(path), "env_spec": meta["env_spec"], "method": meta.get("method")}
    return env, dict(policies), info
