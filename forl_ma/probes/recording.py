"""Record probe datasets from any policy-per-agent mapping in any PettingZoo ``ParallelEnv``.

What is recorded per agent and step: see :class:`~forl_ma.probes.dataset.AgentTrajectories`.
Sizes are counted in *env steps* (one parallel step = one transition for each live agent); a
split ends exactly at its size, cutting the last episode there (the cut episode simply ends
early in the data: no sample, history or target crosses it). The three splits are recorded as
separate runs with disjoint reset seeds (``seed``, ``seed + 1_000_003``, ``seed + 2_000_006``,
incremented per episode), so no episode is shared between splits.

The steps come from the one rollout loop, :func:`forl_ma.runs.rollout.rollout`.

FoRL agents (env is, or wraps, a :class:`~forl_ma.forl.FoRLWrapper`): the policy receives and
returns the augmented observation/action; ``obs`` stores the env part only
(``wrapper.split_observation``), ``policy_obs`` the full input, ``actions`` element 0 of the
augmented action and ``forecasts`` the L announced actions (``infos[agent]["forecast"]``).
"""

from __future__ import annotations

import time
from collections.abc import Mapping

import numpy as np
from tqdm.auto import tqdm

from forl_ma.forl.layout import PrimitiveAction
from forl_ma.probes.dataset import AgentTrajectories, ProbeDataset
from forl_ma.runs.rollout import as_policies, find_forl_wrapper, rollout

__all__ = ["find_forl_wrapper", "record_split", "record_dataset", "SPLIT_SEED_OFFSETS"]

SPLIT_SEED_OFFSETS = {"train": 0, "val": 1_000_003, "test": 2_000_006}


def _flat(obs) -> np.ndarray:
    """An env observation as the flat float32 vector that datasets store."""
    if isinstance(obs, dict):
        return np.concatenate([np.asarray(obs[k], dtype=np.float32).reshape(-1) for k in sorted(obs)])
    return np.asarray(obs, dtype=np.float32).reshape(-1)


def _primitive_space(env, agent):
    w = find_forl_wrapper(env)
    if w is not None and agent in w.forl_agents:
        return w.primitive_action_space(agent)
    return env.action_space(agent)


class _Buffers:
    def __init__(self):
        self.cols: dict[str, list] = {}

    def add(self, **kw):
        for k, v in kw.items():
            if v is None:
                continue
            self.cols.setdefault(k, []).append(v)

    def build(self) -> AgentTrajectories | None:
        if not self.cols.get("obs"):
            return None
        out = {}
        n = len(self.cols["obs"])
        for k, vals in self.cols.items():
            if len(vals) != n:  # a field some steps lacked: drop it rather than misalign
                continue
            arr = np.stack(vals)
            if arr.dtype == np.float64:
                arr = arr.astype(np.float32)
            out[k] = arr
        return AgentTrajectories(**out)


def record_split(
    env,
    policies: Mapping[str, object],
    n_steps: int,
    seed: int = 0,
    desc: str = "record",
    progress: bool = True,
    deterministic: bool = True,
) -> dict[str, AgentTrajectories]:
    """Roll out ``policies`` in ``env`` for exactly ``n_steps`` env steps and return per-agent data.

    Args:
        env: a PettingZoo ``ParallelEnv`` (possibly a FoRLWrapper or wrapping one).
        policies: agent id → SB3 model, :class:`ProbePolicy` or callable; one object may
            serve several agents (parameter sharing: their observations are batched).
        n_steps: env steps to record (> 0).
        seed: reset seed of the first episode; episode k uses ``seed + k``.
    Returns:
        ``{agent: AgentTrajectories}`` (agents that never acted are left out).
    """
    if n_steps <= 0:
        raise ValueError(f"n_steps must be > 0, got {n_steps}")
    pols = as_policies(dict(policies), list(env.possible_agents), deterministic=deterministic)
    wrapper = find_forl_wrapper(env)
    forl = set(wrapper.forl_agents) if wrapper is not None else set()
    specs = {a: PrimitiveAction.of(_primitive_space(env, a), a) for a in env.possible_agents}
    bufs = {a: _Buffers() for a in env.possible_agents}
    bar = tqdm(total=n_steps, desc=desc, unit="step", disable=not progress, mininterval=1.0)
    try:
        for step in rollout(env, pols, steps=n_steps, seed=seed):
            for a in step.agents:
                out, j = step.outputs[a]
                spec = specs[a]
                act = np.asarray(out.actions[j])
                forecast = fprobs = None
                if a in forl:
                    env_obs, fb = wrapper.split_observation(a, step.obs[a])
                    env_obs = np.asarray(env_obs, dtype=np.float32).reshape(-1)
                    policy_obs = np.concatenate([env_obs, np.asarray(fb, dtype=np.float32).reshape(-1)])
                    layout = wrapper.layout(a)
                    forecast = (step.infos or {}).get(a, {}).get("forecast")
                    if forecast is None:
                        forecast = layout.elements(act.reshape(-1))
                    dtype = np.int64 if spec.discrete else np.float32
                    forecast = layout.elements(np.asarray(forecast, dtype=dtype).reshape(-1))  # (L,) or (L, d)
                    executed = np.asarray(forecast[0]).copy()  # A_t: the first element
                else:
                    env_obs, policy_obs = _flat(step.obs[a]), None
                    executed = np.int64(act) if spec.discrete else act.astype(np.float32).reshape(spec.dim)
                probs = mean = None
                if out.probs is not None:
                    pr = np.asarray(out.probs[j], dtype=np.float32)
                    if a in forl and pr.ndim == 2:  # (L, n): one row per head
                        fprobs = pr[np.arange(pr.shape[0]), forecast]
                        probs = pr[0]
                    else:
                        probs = pr.reshape(-1)
                if out.mean is not None:
                    mean = np.asarray(out.mean[j], dtype=np.float32).reshape(-1)[: spec.dim]
                hidden = None if out.hidden is None else np.asarray(out.hidden[j], dtype=np.float32)
                bufs[a].add(
                    obs=env_obs,
                    actions=executed,
                    episode=np.int64(step.episode),
                    t=np.int64(step.t),
                    policy_obs=policy_obs,
                    forecasts=forecast,
                    forecast_probs=fprobs,
                    probs=probs,
                    action_mean=mean,
                    hidden=hidden,
                )
            bar.update(1)
    finally:
        bar.close()
    out: dict[str, AgentTrajectories] = {}
    for a, b in bufs.items():
        tr = b.build()
        if tr is not None:
            out[a] = tr
    return out


def record_dataset(
    env,
    policies: Mapping[str, object],
    n_train: int = 100_000,
    n_val: int = 50_000,
    n_test: int = 50_000,
    seed: int = 0,
    progress: bool = True,
    deterministic: bool = True,
    meta: dict | None = None,
) -> ProbeDataset:
    """Record train/val/test splits (defaults 100k/50k/50k env steps, the paper's sizes) with the
    policies acting deterministically (mode) unless ``deterministic=False``."""
    wrapper = find_forl_wrapper(env)
    specs = {a: PrimitiveAction.of(_primitive_space(env, a), a) for a in env.possible_agents}
    splits = {}
    timing = {}
    for name, n in (("train", n_train), ("val", n_val), ("test", n_test)):
        t0 = time.perf_counter()
        splits[name] = record_split(
            env,
            policies,
            n,
            seed=seed + SPLIT_SEED_OFFSETS[name],
            desc=f"record {name}",
            progress=progress,
            deterministic=deterministic,
        )
        timing[name] = time.perf_counter() - t0
    m = {
        "sizes": {"train": n_train, "val": n_val, "test": n_test},
        "size_unit": "env steps",
        "seed": seed,
        "split_seed_offsets": SPLIT_SEED_OFFSETS,
        "deterministic": deterministic,
        "record_seconds": timing,
        "forl": None
        if wrapper is None
        else {
            "agents": list(wrapper.forl_agents),
            "horizon": wrapper.horizon,
            "kappa": wrapper.kappa,
            "beta": wrapper.beta,
            "feedback": wrapper.feedback,
        },
        "created_unix": time.time(),
    }
    m.update(meta or {})
    return ProbeDataset(splits=splits, action_specs=specs, meta=m)
