"""Recorded probe datasets: per agent and split, flat per-step arrays with episode ids; saving
as compressed ``.npz`` plus a JSON manifest, both written atomically (temp file + ``os.replace``).

On-disk layout of a dataset folder::

    manifest.json          # env, agents, action specs, sizes, seeds, fields, versions
    train.npz val.npz test.npz   # keys "a{i}__{field}", i = index of the agent in manifest["agents"]
"""

from __future__ import annotations

import functools
import json
import os
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

from forl_ma.forl.layout import PrimitiveAction
from forl_ma.utils.io import atomic_writer, to_json_text

__all__ = [
    "ActionSpec",
    "PrimitiveAction",
    "AgentTrajectories",
    "ProbeDataset",
    "save_dataset",
    "load_dataset",
    "history_index",
]

SPLITS = ("train", "val", "test")


#: the agent's *primitive* action space as the probes store it in the manifest
#: (``{"kind", "n", "dim", "low", "high"}``): the same concept as the FoRL layout's
ActionSpec = PrimitiveAction


@dataclass
class AgentTrajectories:
    """One agent's recorded steps in one split, in time order, episodes contiguous.

    Attributes:
        obs: (N, d) float32, the env's own observation flattened (for a FoRL agent *without*
            the forecast feedback, so that every agent is probed on the same inputs).
        actions: (N,) int64 executed actions (discrete) or (N, d) float32 (continuous).
        episode: (N,) int64 episode index within the split (non-decreasing).
        t: (N,) int64 step index inside the episode (0 at reset).
        policy_obs: (N, d') float32 what the policy actually saw (FoRL: obs ⊕ feedback), only
            when it differs from ``obs``.
        forecasts: (N, L) int64 / (N, L, d) float32 announcements (FoRL agents only).
        forecast_probs: (N, L) float32 probability of each announced action (FoRL discrete).
        probs: (N, n) float32 executed-action probabilities (discrete, when known).
        action_mean: (N, d) float32 action mean (continuous, when known).
        hidden: (N, H) float32 actor's last hidden layer activations (when the policy has one).
    """

    obs: np.ndarray
    actions: np.ndarray
    episode: np.ndarray
    t: np.ndarray
    policy_obs: np.ndarray | None = None
    forecasts: np.ndarray | None = None
    forecast_probs: np.ndarray | None = None
    probs: np.ndarray | None = None
    action_mean: np.ndarray | None = None
    hidden: np.ndarray | None = None

    def __post_init__(self):
        n = len(self.obs)
        for f in fields(self):
            v = getattr(self, f.name)
            if v is not None and len(v) != n:
                raise ValueError(f"field {f.name!r} has {len(v)} steps but obs has {n}")
        if n and np.any(np.diff(self.episode) < 0):
            raise ValueError("episode ids must be non-decreasing (episodes contiguous, in order)")

    def __len__(self) -> int:
        return len(self.obs)

    @property
    def n_episodes(self) -> int:
        return int(len(np.unique(self.episode))) if len(self) else 0

    def arrays(self) -> dict[str, np.ndarray]:
        return {f.name: getattr(self, f.name) for f in fields(self) if getattr(self, f.name) is not None}

    def subset(self, index: np.ndarray) -> AgentTrajectories:
        return AgentTrajectories(**{k: v[index] for k, v in self.arrays().items()})

    def require_nonempty(self, what: str = "dataset") -> None:
        if len(self) == 0:
            raise ValueError(f"{what} is empty (0 recorded steps)")


@dataclass
class ProbeDataset:
    """Recorded data for every agent: ``splits[split][agent] -> AgentTrajectories``."""

    splits: dict[str, dict[str, AgentTrajectories]]
    action_specs: dict[str, ActionSpec]
    meta: dict = field(default_factory=dict)

    @property
    def agents(self) -> list[str]:
        return list(self.action_specs)

    def get(self, split: str, agent: str) -> AgentTrajectories:
        if split not in self.splits:
            raise KeyError(f"split {split!r} not in dataset (have {sorted(self.splits)})")
        if agent not in self.splits[split]:
            raise KeyError(f"agent {agent!r} not in split {split!r} (have {sorted(self.splits[split])})")
        return self.splits[split][agent]


def _write_npz(fh, payload: dict) -> None:
    np.savez_compressed(fh, **payload)


def save_dataset(ds: ProbeDataset, folder: str | os.PathLike) -> Path:
    """Write ``ds`` into ``folder`` (created): one compressed npz per split and manifest.json.
    Each file is written to a temp file and moved into place with ``os.replace``; the manifest
    is written last, so a folder with a manifest is complete."""
    folder = Path(folder)
    agents = ds.agents
    manifest = {
        "format": "forl_ma.probes.dataset/1",
        "agents": agents,
        "action_specs": {a: ds.action_specs[a].to_json() for a in agents},
        "splits": {},
        "meta": ds.meta,
    }
    for split, per_agent in ds.splits.items():
        payload = {}
        info = {}
        for i, a in enumerate(agents):
            if a not in per_agent:
                continue
            arrs = per_agent[a].arrays()
            for k, v in arrs.items():
                payload[f"a{i}__{k}"] = v
            info[a] = {"steps": len(per_agent[a]), "episodes": per_agent[a].n_episodes, "fields": sorted(arrs)}
        atomic_writer(folder / f"{split}.npz", functools.partial(_write_npz, payload=payload))
        manifest["splits"][split] = info
    text = to_json_text(manifest).encode()
    atomic_writer(folder / "manifest.json", lambda fh: fh.write(text))
    return folder


def load_dataset(folder: str | os.PathLike) -> ProbeDataset:
    """Read a folder written by :func:`save_dataset`."""
    folder = Path(folder)
    mpath = folder / "manifest.json"
    if not mpath.exists():
        raise FileNotFoundError(f"no manifest.json in {folder} (not a probe dataset, or recording did not finish)")
    manifest = json.loads(mpath.read_text())
    agents = manifest["agents"]
    specs = {a: ActionSpec.from_json(manifest["action_specs"][a]) for a in agents}
    splits: dict[str, dict[str, AgentTrajectories]] = {}
    for split in manifest["splits"]:
        with np.load(folder / f"{split}.npz") as z:
            per_agent = {}
            for i, a in enumerate(agents):
                prefix = f"a{i}__"
                arrs = {k[len(prefix) :]: z[k] for k in z.files if k.startswith(prefix)}
                if arrs:
                    per_agent[a] = AgentTrajectories(**arrs)
            splits[split] = per_agent
    return ProbeDataset(splits=splits, action_specs=specs, meta=manifest.get("meta", {}))


def history_index(episode: np.ndarray, starts: np.ndarray, K: int) -> np.ndarray:
    """Gather indices of the K-step history ending at each start: (M, K), entry [j, K-1] is
    starts[j], entry [j, K-1-m] is starts[j]-m if that step is in the same episode, else -1
    (padding before the episode start; the models mask it)."""
    episode = np.asarray(episode)
    offs = np.arange(-(K - 1), 1)[None, :]
    idx = starts[:, None] + offs
    ok = idx >= 0
    idx_c = np.where(ok, idx, 0)
    ok &= episode[idx_c] == episode[starts][:, None]
    return np.where(ok, idx, -1)
