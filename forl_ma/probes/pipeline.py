"""Record (or reuse) a dataset for one target and run every probe on it."""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

from forl_ma.probes.dataset import ProbeDataset, load_dataset, save_dataset
from forl_ma.probes.loading import ProbeTarget
from forl_ma.probes.recording import record_dataset
from forl_ma.probes.report import ProbeConfig, probe_dataset
from forl_ma.runs.run_folder import latest_checkpoint

__all__ = ["dataset_for", "probe_target", "target_key"]


def target_key(target: ProbeTarget, deterministic: bool = True) -> str:
    """Content hash (sha256, hex) of what a recorded dataset depends on: the target's kind, env
    and options (``target.info`` minus paths), the action mode and, for a run folder, model
    zip or RLlib checkpoint, the bytes of its config and weight files. Two targets with the same key record the
    same data; a renamed or copied run keeps its key, a retrained one with the same folder
    name gets a new one."""
    info = {k: v for k, v in target.info.items() if k not in ("path", "run")}
    digest = hashlib.sha256(
        json.dumps({"info": info, "deterministic": bool(deterministic)}, sort_keys=True, default=str).encode()
    )
    path = target.info.get("path")
    if path is not None:
        path = Path(path)
        if target.info.get("kind") == "rllib":  # an RLlib checkpoint: its modules' files
            files = sorted(f for f in (path / "learner_group" / "learner" / "rl_module").rglob("*") if f.is_file())
        elif path.is_dir():
            ckpt = latest_checkpoint(path)
            files = [path / "config.json"] + (sorted(ckpt.iterdir()) if ckpt is not None else [path / "model.zip"])
        else:
            files = [path]
        for file in files:
            if file.name != "state.json" and file.is_file():  # (state.json also holds RNG states and metrics)
                digest.update(file.name.encode())
                digest.update(hashlib.sha256(file.read_bytes()).digest())
    return digest.hexdigest()


def dataset_for(
    target: ProbeTarget,
    n_train: int,
    n_val: int,
    n_test: int,
    seed: int = 0,
    dataset_dir: str | Path | None = None,
    deterministic: bool = True,
    progress: bool = True,
) -> ProbeDataset:
    """Load ``dataset_dir`` if it holds a finished dataset of the same target (by
    :func:`target_key`), sizes and seed, else record one (and save it there when
    ``dataset_dir`` is given)."""
    key = target_key(target, deterministic)
    if dataset_dir is not None and (Path(dataset_dir) / "manifest.json").exists():
        ds = load_dataset(dataset_dir)
        m = ds.meta
        if (
            m.get("sizes") == {"train": n_train, "val": n_val, "test": n_test}
            and m.get("seed") == seed
            and m.get("target_key") == key
        ):
            print(f"reusing recorded dataset {dataset_dir}", file=sys.stderr)
            return ds
        print(f"dataset in {dataset_dir} is of another target or has other sizes/seed; recording anew", file=sys.stderr)
    ds = record_dataset(
        target.env,
        target.policies,
        n_train,
        n_val,
        n_test,
        seed=seed,
        progress=progress,
        deterministic=deterministic,
        meta={"target": target.label, "target_info": target.info, "target_key": key},
    )
    if dataset_dir is not None:
        save_dataset(ds, dataset_dir)
    return ds


def probe_target(
    target: ProbeTarget,
    config: ProbeConfig,
    n_train: int = 100_000,
    n_val: int = 50_000,
    n_test: int = 50_000,
    seed: int = 0,
    dataset_dir: str | Path | None = None,
    deterministic: bool = True,
) -> tuple[dict, ProbeDataset]:
    """Dataset + all probes for ``target``; returns (report, dataset)."""
    ds = dataset_for(target, n_train, n_val, n_test, seed, dataset_dir, deterministic, config.progress)
    report = probe_dataset(ds, target.policies, config, label=target.label)
    report["meta"]["target"] = {"label": target.label, **{k: v for k, v in target.info.items() if k != "run"}}
    return report, ds
