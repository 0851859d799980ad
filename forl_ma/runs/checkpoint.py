"""A checkpoint format that cannot run code: tensors in ``safetensors``, everything else in JSON.

A checkpoint is a folder:

* ``policy.safetensors``: the policy's ``state_dict`` (every tensor of the networks);
* ``optimizer.safetensors``: the tensors of the optimizer's state (Adam's moments and steps);
* ``state.json``: format tag, model class, observation/action spaces (Box, Discrete,
  MultiDiscrete, MultiBinary), the counters needed to resume (``num_timesteps``, ``_n_updates``,
  target step count), the optimizer's non-tensor state (param groups) and the random-number
  generators' states (torch's as a uint8 tensor in ``optimizer.safetensors``, numpy's and
  Python's as integers).

Loading reads only these files: the model is rebuilt by the caller (``build``, e.g.
:func:`forl_ma.runs.training.build_model` from the run's ``config.json``) on a :class:`SpacesEnv`
carrying the stored spaces, then the tensors are copied in. Nothing is unpickled. SB3's own
``.zip`` (whose ``data`` member holds cloudpickled objects) is read only through
:func:`load_sb3_zip` with ``trust_pickle=True``; without it a clear :class:`UntrustedPickleError`.

Writes are atomic: the folder is assembled under a temporary name in the same parent and
renamed into place, so a reader (or a run killed mid-write) never sees half a checkpoint; on
any error (disk full, Ctrl-C) the temporary folder is removed.
"""

from __future__ import annotations

import json
import os
import random
import re
import shutil
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from safetensors import SafetensorError
from safetensors.torch import load_file, save_file
from stable_baselines3.common.vec_env import VecEnv

__all__ = [
    "FORMAT",
    "Snapshot",
    "SpacesEnv",
    "UntrustedPickleError",
    "capture",
    "is_checkpoint",
    "load_checkpoint",
    "load_sb3_zip",
    "read_state",
    "restore",
    "restore_rng",
    "space_from_json",
    "space_to_json",
    "write_checkpoint",
]

FORMAT = "forl-ma-checkpoint/1"
POLICY_FILE = "policy.safetensors"
OPTIMIZER_FILE = "optimizer.safetensors"
STATE_FILE = "state.json"
_RNG_KEY = "__rng_torch__"


class UntrustedPickleError(ValueError):
    """A file that can only be read by unpickling it (SB3 ``.zip``) and was not marked trusted."""


# --------------------------------------------------------------------------------------- spaces


def _floats(a: np.ndarray) -> list:
    """Float array → nested list with ±inf as strings (strict JSON has no infinities)."""
    return [("inf" if v > 0 else "-inf") if np.isinf(v) else float(v) for v in a.ravel()]


def space_to_json(space: spaces.Space) -> dict:
    """JSON description of a gymnasium space (Box, Discrete, MultiDiscrete, MultiBinary).

    Raises:
        TypeError: for any other space.
    """
    if isinstance(space, spaces.Box):
        return {
            "type": "Box",
            "shape": list(space.shape),
            "dtype": str(space.dtype),
            "low": _floats(space.low),
            "high": _floats(space.high),
        }
    if isinstance(space, spaces.Discrete):
        return {"type": "Discrete", "n": int(space.n), "start": int(space.start)}
    if isinstance(space, spaces.MultiDiscrete):
        return {"type": "MultiDiscrete", "nvec": space.nvec.tolist(), "start": space.start.tolist()}
    if isinstance(space, spaces.MultiBinary):
        return {"type": "MultiBinary", "n": np.asarray(space.n).tolist()}
    raise TypeError(f"cannot store a {type(space).__name__} space in a checkpoint")


def space_from_json(data: dict) -> spaces.Space:
    """Inverse of :func:`space_to_json`; raises ValueError on anything it did not write."""
    if not isinstance(data, dict) or "type" not in data:
        raise ValueError(f"not a stored space: {data!r}")
    kind = data["type"]
    if kind == "Box":
        shape = tuple(int(s) for s in data["shape"])
        dtype = np.dtype(data["dtype"])
        low = np.array([float(v) for v in data["low"]], dtype=np.float64).reshape(shape)
        high = np.array([float(v) for v in data["high"]], dtype=np.float64).reshape(shape)
        return spaces.Box(low.astype(dtype), high.astype(dtype), shape=shape, dtype=dtype)
    if kind == "Discrete":
        return spaces.Discrete(int(data["n"]), start=int(data.get("start", 0)))
    if kind == "MultiDiscrete":
        return spaces.MultiDiscrete(
            np.array(data["nvec"], dtype=np.int64), start=np.array(data["start"], dtype=np.int64)
        )
    if kind == "MultiBinary":
        return spaces.MultiBinary(data["n"])
    raise ValueError(f"unknown stored space type {kind!r}")


class SpacesEnv(VecEnv):
    """A vec env that only carries spaces: lets a model be built (network shapes) without
    starting a simulator. Stepping or resetting it is an error. ``action_masking`` says whether
    the stored model was a masked learner (the model builders read it, as from a real vec env)."""

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        num_envs: int = 1,
        action_masking: bool = False,
    ):
        super().__init__(num_envs, observation_space, action_space)
        self.action_masking = action_masking

    def _unusable(self, *args, **kwargs):
        raise RuntimeError("SpacesEnv only describes spaces; give the model a real env (model.set_env)")

    reset = step_async = step_wait = set_attr = env_method = _unusable

    def get_attr(self, attr_name: str, indices=None) -> list:
        if attr_name == "render_mode":  # (asked by VecEnv's constructor)
            return [None] * self.num_envs
        return self._unusable()

    def close(self) -> None:
        pass

    def seed(self, seed: int | None = None) -> list[None]:
        return [None] * self.num_envs

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False] * self.num_envs


# ------------------------------------------------------------------------------------- snapshot


@dataclass
class Snapshot:
    """A model's trainable state at one moment, held in memory (tensors copied).

    Attributes:
        policy: the policy's state dict (tensor copies).
        optimizer_tensors: flattened optimizer tensors, key ``"<param index>.<name>"``.
        state: JSON-able rest (class, spaces, counters, param groups, RNG states, ``extra``).
    """

    policy: dict[str, th.Tensor]
    optimizer_tensors: dict[str, th.Tensor]
    state: dict

    @property
    def num_timesteps(self) -> int:
        return int(self.state["counters"]["num_timesteps"])


def capture(model, extra: dict | None = None) -> Snapshot:
    """Copy ``model``'s policy, optimizer, counters and the global RNG states.

    Args:
        model: an SB3 on-policy model (PPO/A2C or the FoRL trainers).
        extra: JSON-able values stored beside (e.g. the target step count, metrics rows).
    """
    policy = {k: v.detach().clone().contiguous() for k, v in model.policy.state_dict().items()}
    opt = model.policy.optimizer.state_dict()
    tensors: dict[str, th.Tensor] = {}
    other: dict[str, dict] = {}
    for idx, values in opt["state"].items():
        for name, value in values.items():
            if isinstance(value, th.Tensor):
                tensors[f"{idx}.{name}"] = value.detach().clone().contiguous()
            else:
                other.setdefault(str(idx), {})[name] = value
    tensors[_RNG_KEY] = th.get_rng_state().clone()
    np_state = np.random.get_state()  # noqa: NPY002 (SB3 samples from the global numpy RNG)
    py_state = random.getstate()
    state = {
        "format": FORMAT,
        "class": type(model).__name__,
        "observation_space": space_to_json(model.observation_space),
        "action_space": space_to_json(model.action_space),
        "n_envs": int(model.n_envs),
        "counters": {"num_timesteps": int(model.num_timesteps), "n_updates": int(getattr(model, "_n_updates", 0))},
        "optimizer": {"param_groups": opt["param_groups"], "state_other": other},
        "rng": {
            "numpy": [np_state[0], np_state[1].tolist(), int(np_state[2]), int(np_state[3]), float(np_state[4])],
            "python": [py_state[0], list(py_state[1]), py_state[2]],
        },
        "extra": dict(extra or {}),
    }
    return Snapshot(policy, tensors, state)


def restore(model, snapshot: Snapshot) -> None:
    """Copy a snapshot's policy, optimizer and counters into ``model`` (same architecture).

    Raises:
        ValueError: when the model class or the tensors' names/shapes do not match.
    """
    if snapshot.state["class"] != type(model).__name__:
        raise ValueError(f"checkpoint holds a {snapshot.state['class']}, not a {type(model).__name__}")
    try:
        model.policy.load_state_dict(snapshot.policy, strict=True)
    except RuntimeError as exc:
        raise ValueError(f"checkpoint weights do not fit the model built from its config: {exc}") from None
    opt_state: dict[int, dict] = {}
    for key, value in snapshot.optimizer_tensors.items():
        if key == _RNG_KEY:
            continue
        idx, name = key.split(".", 1)
        opt_state.setdefault(int(idx), {})[name] = value.clone()
    for idx, values in snapshot.state["optimizer"]["state_other"].items():
        opt_state.setdefault(int(idx), {}).update(values)
    groups = [
        dict(g, betas=tuple(g["betas"])) if "betas" in g else dict(g)
        for g in snapshot.state["optimizer"]["param_groups"]
    ]
    model.policy.optimizer.load_state_dict({"state": opt_state, "param_groups": groups})
    model.num_timesteps = snapshot.num_timesteps
    model._n_updates = int(snapshot.state["counters"]["n_updates"])


def restore_rng(snapshot: Snapshot) -> None:
    """Set torch's, numpy's and Python's global generators to the snapshot's states."""
    th.set_rng_state(snapshot.optimizer_tensors[_RNG_KEY].clone())
    kind, keys, pos, has_gauss, cached = snapshot.state["rng"]["numpy"]
    np_state = (kind, np.array(keys, dtype=np.uint32), pos, has_gauss, cached)
    np.random.set_state(np_state)  # noqa: NPY002 (SB3 samples from the global numpy RNG)
    version, internal, gauss = snapshot.state["rng"]["python"]
    random.setstate((version, tuple(internal), gauss))


# ---------------------------------------------------------------------------------------- files


def write_checkpoint(snapshot: Snapshot, directory: str | Path) -> Path:
    """Write ``snapshot`` as the checkpoint folder ``directory`` (which must not exist yet).

    Assembled in a temporary sibling folder, fsynced, then renamed; on any error the
    temporary folder is removed and the error re-raised (``directory`` never appears half-written).
    """
    directory = Path(directory)
    if directory.exists():
        raise FileExistsError(f"checkpoint {directory} already exists")
    directory.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=directory.parent, prefix=f".{directory.name}.", suffix=".tmp"))
    try:
        _save_tensors(snapshot.policy, tmp / POLICY_FILE)
        _save_tensors(snapshot.optimizer_tensors, tmp / OPTIMIZER_FILE)
        (tmp / STATE_FILE).write_text(json.dumps(snapshot.state, indent=1) + "\n")
        for name in (POLICY_FILE, OPTIMIZER_FILE, STATE_FILE):
            with open(tmp / name, "rb") as fh:
                os.fsync(fh.fileno())
        os.rename(tmp, directory)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return directory


def _save_tensors(tensors: dict[str, th.Tensor], path: Path) -> None:
    """``safetensors`` save; its I/O errors (reported as ``SafetensorError``) become OSError."""
    try:
        save_file(tensors, str(path), metadata={"format": FORMAT})
    except SafetensorError as exc:
        found = re.search(r"os error (\d+)", str(exc))
        if found is None:
            raise
        code = int(found.group(1))
        raise OSError(code, os.strerror(code), str(path)) from exc


def is_checkpoint(directory: str | Path) -> bool:
    directory = Path(directory)
    return all((directory / n).is_file() for n in (POLICY_FILE, OPTIMIZER_FILE, STATE_FILE))


def read_state(directory: str | Path) -> dict:
    """``state.json`` of a checkpoint folder, checked for the format tag."""
    path = Path(directory) / STATE_FILE
    try:
        state = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path} is not valid JSON: {exc}") from None
    if not isinstance(state, dict) or state.get("format") != FORMAT:
        raise ValueError(f"{path} is not a {FORMAT} checkpoint")
    return state


def read_snapshot(directory: str | Path) -> Snapshot:
    """Read a checkpoint folder into memory (tensors and JSON only)."""
    directory = Path(directory)
    if not is_checkpoint(directory):
        raise FileNotFoundError(
            f"{directory} is not a checkpoint (needs {POLICY_FILE}, {OPTIMIZER_FILE}, {STATE_FILE})"
        )
    state = read_state(directory)
    return Snapshot(load_file(str(directory / POLICY_FILE)), load_file(str(directory / OPTIMIZER_FILE)), state)


def load_checkpoint(directory: str | Path, build: Callable[[VecEnv], Any], with_rng: bool = False) -> Any:
    """Rebuild a model from a checkpoint folder without unpickling anything.

    Args:
        directory: the checkpoint folder.
        build: makes the model from an env that carries the stored spaces, e.g.
            ``lambda env: build_model(config, env)``.
        with_rng: also set the global RNGs to their stored states (resuming a run).
    Returns:
        the model with its policy, optimizer and counters restored; ``model.env`` is None
        (give it a real env with ``set_env`` to train).
    """
    snap = read_snapshot(directory)
    env = SpacesEnv(
        space_from_json(snap.state["observation_space"]),
        space_from_json(snap.state["action_space"]),
        int(snap.state.get("n_envs", 1)),
        action_masking=snap.state.get("class") == "MaskablePPO",  # a plain learner on a masked env
    )
    model = build(env)
    restore(model, snap)
    if with_rng:
        restore_rng(snap)
    model.env = None
    return model


def load_sb3_zip(path: str | Path, model_cls, trust_pickle: bool = False, device: str = "cpu", **kwargs) -> Any:
    """Load an SB3 ``.zip`` with ``model_cls.load`` — which unpickles its ``data`` member and so
    can run code — only when the caller vouches for the file.

    Raises:
        UntrustedPickleError: unless ``trust_pickle`` is True.
    """
    if not trust_pickle:
        raise UntrustedPickleError(
            f"{path} is an SB3 zip, which can only be read by unpickling it (that runs any code stored in it); "
            "refusing. Load a forl-ma run folder (policy weights in safetensors) instead, or pass "
            "trust_pickle=True / --trust-pickle if you made this file yourself"
        )
    return model_cls.load(path, device=device, **kwargs)
