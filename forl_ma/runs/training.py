"""Training runs: a config dataclass, env factories, and a run folder that is never half-written.

A run folder holds ``config.json`` (the exact :class:`TrainConfig`), ``run.json`` (status, pid,
host, heartbeat, timesteps, steps/s, command), ``metrics.csv``/``metrics.json`` (one row per
rollout, see :class:`~forl_ma.runs.callbacks.ForecastMetricsCallback`), ``tb/`` (TensorBoard),
``checkpoints/`` (the model in a format that cannot run code: safetensors + JSON, see
:mod:`forl_ma.runs.checkpoint`; written every ``checkpoint_every`` steps and at the end) and
``model.zip`` (SB3's own format, for SB3 users; never read by forl-ma unless trusted). See
:mod:`forl_ma.runs.run_folder` for locking, status and the layout. Every file is written to a
temporary name and renamed, so an interrupted run (Ctrl-C or SIGTERM) leaves complete files
only: ``run.json`` then says ``"status": "interrupted"`` and the last checkpoint holds the
policy as it was at the last rollout boundary; :func:`resume` continues it.

Methods (paper section 4): ``ppo`` (plain SB3 PPO on the raw env, no forecasts), ``rc``
(FoRL wrapper with κ, λ = 0), ``lc`` (κ = 0, λ > 0), ``rc+lc`` (both).

Determinism: a seed fixes the env seeds (env copy i resets with ``seed + i``), the action
sampling and the network initialisation, so two runs with the same config on the same machine
and torch build give the same result in one thread; across machines, torch versions or thread
counts the floating-point order may differ and results drift.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import torch as th
from pettingzoo import ParallelEnv

from stable_baselines3.common.callbacks import CallbackList

from forl_ma.runs.callbacks import ForecastMetricsCallback
from forl_ma.runs.checkpoint import capture, load_checkpoint, load_sb3_zip, read_snapshot, restore
from forl_ma.runs.run_folder import (
    CheckpointCallback,
    CheckpointWriteError,
    RunFolder,
    latest_checkpoint,
    signals_as_interrupt,
    signals_deferred,
    unsafe_env_options,
)
from forl_ma.agents.forl_ppo import ENTROPY_HEADS, FoRLA2C, FoRLPPO
from forl_ma.forl.wrapper import FoRLWrapper
from forl_ma.agents.vec_env import ParallelVecEnv
from forl_ma.envs.registry import make_parallel_env
from forl_ma.utils import write_csv_atomic, write_json_atomic
from forl_ma.utils.validation import require_finite

METHODS = ("ppo", "rc", "lc", "rc+lc")
ALGOS = ("ppo", "a2c")

#: Per-env defaults (RL Zoo's tuned PPO settings for LunarLander; paper: 256-256 MLP, 8 envs).
ENV_DEFAULTS: dict[str, dict[str, Any]] = {
    "lunarlander_v0": dict(
        n_envs=8,
        algo_kwargs=dict(n_steps=1024, batch_size=64, n_epochs=4, gamma=0.999, gae_lambda=0.98, ent_coef=0.01),
    ),
    # SUMO envs: one worker process per simulation (libsumo holds one per process); the reward
    # (≈ −50 per 3 s decision at moderate demand) is scaled by 0.01 for the value function.
    **{
        name: dict(
            n_envs=2,
            subprocess=True,
            env_kwargs=dict(reward_scale=0.01),
            algo_kwargs=dict(n_steps=256, batch_size=128, n_epochs=10, gamma=0.99, gae_lambda=0.95, ent_coef=0.01),
        )
        for name in ("intersection_v0", "arterial_v0", "grid_v0", "tsc_v0")
    },
    "highway_v0": dict(
        n_envs=8,
        algo_kwargs=dict(n_steps=256, batch_size=64, n_epochs=10, gamma=0.9, gae_lambda=0.95, learning_rate=5e-4),
    ),
}


@dataclass
class TrainConfig:
    """Everything that defines a training run (saved verbatim as ``config.json``).

    ``kappa`` is RC's κ (reward units per mismatching forecast, eq. 8), ``lam`` LC's λ (eq. 10),
    ``beta`` the decay β shared by both; ``horizon`` is L. ``method`` decides which of κ/λ
    are active; the inactive one is stored as 0.
    """

    env: str = "lunarlander_v0"
    env_kwargs: dict = field(default_factory=dict)
    method: str = "rc+lc"
    algo: str = "ppo"
    horizon: int = 5
    kappa: float = 0.1
    beta: float = 1.0
    lam: float = 0.5
    entropy_heads: str = "all"  # "executed": ent_coef's bonus on A_t's head only (FoRL methods)
    feedback: bool = True
    timesteps: int = 1_000_000
    seed: int = 0
    n_envs: int | None = None
    subprocess: bool | None = None  # None: the env's default (True for SUMO envs)
    net_arch: list[int] = field(default_factory=lambda: [256, 256])
    algo_kwargs: dict = field(default_factory=dict)
    torch_threads: int = 1
    init_from: str | None = None  # run folder this run fine-tunes (None: trained from scratch)

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ValueError(f"method must be one of {METHODS}, got {self.method!r}")
        if self.algo not in ALGOS:
            raise ValueError(f"algo must be one of {ALGOS}, got {self.algo!r}")
        if self.horizon < 1:
            raise ValueError(f"horizon L must be ≥ 1, got {self.horizon}")
        if self.entropy_heads not in ENTROPY_HEADS:
            raise ValueError(f"entropy_heads must be one of {ENTROPY_HEADS}, got {self.entropy_heads!r}")
        from forl_ma.envs.registry import ENV_MODULES

        if self.env not in ENV_MODULES:
            raise ValueError(f"unknown env {self.env!r}; known envs: {', '.join(sorted(ENV_MODULES))}")
        if self.timesteps <= 0:
            raise ValueError(f"timesteps must be > 0, got {self.timesteps}")
        if self.method in ("ppo", "lc"):
            self.kappa = 0.0
        if self.method in ("ppo", "rc"):
            self.lam = 0.0
        defaults = ENV_DEFAULTS.get(self.env, {})
        if self.n_envs is None:
            self.n_envs = defaults.get("n_envs", 8)
        if self.subprocess is None:
            self.subprocess = bool(defaults.get("subprocess", False))
        self.env_kwargs = {**defaults.get("env_kwargs", {}), **self.env_kwargs}
        self.algo_kwargs = {**defaults.get("algo_kwargs", {}), **self.algo_kwargs}

    @property
    def forl(self) -> bool:
        return self.method != "ppo"

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> "TrainConfig":
        names = {f.name for f in dataclasses.fields(cls)}
        return cls(**{k: v for k, v in data.items() if k in names})


@dataclass(frozen=True)
class EnvFactory:
    """Picklable zero-argument env builder (what worker processes receive).

    Builds ``make_parallel_env(name, **env_kwargs)`` and, when ``forl`` is given, wraps it in
    ``FoRLWrapper(env, **forl)``. An env that carries a ``forecast_channel`` (a traffic env with
    GLOSA) gets the wrapper's announcements published into it, stamped with its ``delta_t`` [s].
    """

    name: str
    env_kwargs: dict = field(default_factory=dict)
    forl: dict | None = None

    def __call__(self) -> ParallelEnv:
        env = make_parallel_env(self.name, **self.env_kwargs)
        if self.forl is None:
            return env
        forl = dict(self.forl)
        forl.setdefault("channel", getattr(env, "forecast_channel", None))
        forl.setdefault("step_length", float(getattr(env, "delta_t", 1.0)))
        return FoRLWrapper(env, **forl)

    @classmethod
    def from_config(cls, config: TrainConfig, **env_overrides) -> "EnvFactory":
        forl = (
            dict(horizon=config.horizon, kappa=config.kappa, beta=config.beta, feedback=config.feedback)
            if config.forl
            else None
        )
        return cls(config.env, {**config.env_kwargs, **env_overrides}, forl)


def build_vec_env(config: TrainConfig) -> ParallelVecEnv:
    factory = EnvFactory.from_config(config)
    return ParallelVecEnv([factory] * config.n_envs, subprocess=config.subprocess)


def build_model(config: TrainConfig, vec_env, tensorboard_log: str | None = None):
    """FoRLPPO/FoRLA2C for the FoRL methods; SB3's own PPO/A2C on the raw env for ``ppo``."""
    algo_cls = FoRLPPO if config.algo == "ppo" else FoRLA2C
    kwargs = dict(config.algo_kwargs)
    if config.algo == "a2c":
        for key in ("batch_size", "n_epochs"):
            kwargs.pop(key, None)
    policy_kwargs = dict(net_arch=list(config.net_arch))
    if not config.forl:
        from stable_baselines3 import A2C, PPO

        base = PPO if config.algo == "ppo" else A2C
        return base("MlpPolicy", vec_env, seed=config.seed, policy_kwargs=policy_kwargs, tensorboard_log=tensorboard_log, **kwargs)
    return algo_cls(
        "MlpPolicy",
        vec_env,
        horizon=config.horizon,
        lam=config.lam,
        beta=config.beta,
        entropy_heads=config.entropy_heads,
        seed=config.seed,
        policy_kwargs=policy_kwargs,
        tensorboard_log=tensorboard_log,
        **kwargs,
    )


def model_class(config: TrainConfig):
    from stable_baselines3 import A2C, PPO

    if not config.forl:
        return PPO if config.algo == "ppo" else A2C
    return FoRLPPO if config.algo == "ppo" else FoRLA2C


def save_model_atomic(model, path: str | Path) -> Path:
    """``model.save`` (SB3's pickled zip, for SB3 interoperability) to a temporary zip in the
    same folder, then rename to ``path``; on any error the temporary file is removed."""
    path = Path(path)
    tmp = path.with_name(f".{path.stem}.zip.tmp")
    try:
        with open(tmp, "wb") as fh:
            model.save(fh)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


#: default steps between periodic checkpoints (rounded up to whole rollouts)
CHECKPOINT_EVERY = 10_000


def _apply_forl_weights(model, config: TrainConfig) -> None:
    """Set the loss-side FoRL settings (λ, β, entropy heads) of a loaded model from ``config``."""
    if config.forl:
        model.lam, model.forecast_beta, model.entropy_heads = config.lam, config.beta, config.entropy_heads


def train(
    config: TrainConfig,
    run_dir: str | Path,
    progress_bar: bool | None = None,
    print_every_s: float | None = 30.0,
    model=None,
    *,
    overwrite: bool = False,
    resume: bool = False,
    checkpoint_every: int | None = None,
) -> Path:
    """Train one run into ``run_dir``; continue it if it is an unfinished run of the same config.

    The folder is validated before anything is created (see
    :meth:`forl_ma.runs.run_folder.RunFolder.open`): absent or empty → a new run; an
    interrupted, failed or dead run of the same config → resumed from its last checkpoint;
    anything else (another config, a finished run, a non-run folder) → FileExistsError unless
    ``overwrite``. A checkpoint is written every ``checkpoint_every`` steps (at rollout
    boundaries) and at the end; SIGTERM counts as Ctrl-C; signals during the final save are
    held back until it is complete.

    Args:
        progress_bar: SB3's tqdm/rich bar (steps/s); default when stdout is a terminal.
        print_every_s: progress lines when there is no bar.
        model: continue training this model (fine-tuning) instead of building a new one.
        overwrite: delete what ``run_dir`` holds first.
        resume: ``run_dir`` must hold an unfinished run; it is continued.
        checkpoint_every: steps between periodic checkpoints (default: the value the run was
            started with, else :data:`CHECKPOINT_EVERY`).
    Returns:
        the run folder.
    Raises:
        FileExistsError / RunLockedError: ``run_dir`` is not acceptable or is being written.
        CheckpointWriteError: the final save failed (the last periodic checkpoint is kept).
        KeyboardInterrupt: after Ctrl-C / SIGTERM, once the run folder is closed.
    """
    run_dir = Path(run_dir)
    config_dict = config.to_dict()
    require_finite("config", config_dict)
    json.dumps(config_dict)  # (TypeError on a value config.json cannot hold)
    with signals_as_interrupt():
        folder = RunFolder.open(run_dir, config_dict, overwrite=overwrite, resume=resume)
        with folder:
            return _train_in(folder, config, progress_bar, print_every_s, model, checkpoint_every)


def _train_in(folder: RunFolder, config: TrainConfig, progress_bar, print_every_s, model, checkpoint_every) -> Path:
    run_dir = folder.path
    th.set_num_threads(config.torch_threads)
    if progress_bar is None:
        progress_bar = sys.stdout.isatty()
    record = folder.record
    every = int(checkpoint_every or record.get("checkpoint_every") or CHECKPOINT_EVERY)
    if folder.mode == "new":
        write_json_atomic(run_dir / "config.json", config.to_dict())
    checkpoint = folder.latest() if folder.mode == "resume" else None
    state = "running"
    folder.start(command=sys.argv, checkpoint_every=every, from_step=0 if checkpoint is None else int(checkpoint.name))
    t0 = time.time()
    vec_env = None
    try:
        resumed_from = None
        vec_env = build_vec_env(config)
        if checkpoint is not None:
            resumed_from = read_snapshot(checkpoint)
            model = load_checkpoint(checkpoint, lambda env: build_model(config, env, tensorboard_log=str(run_dir / "tb")))
            model.set_env(vec_env)
            vec_env.seed(config.seed + model.num_timesteps)  # episodes restart here (env state is not stored)
        elif model is None and folder.mode == "resume" and config.init_from:
            _, model = load_run(config.init_from)  # a fine-tuning run killed before its first checkpoint
            _apply_forl_weights(model, config)
        if model is None:
            model = build_model(config, vec_env, tensorboard_log=str(run_dir / "tb"))
        elif checkpoint is None:
            model.set_env(vec_env)
        steps0 = model.num_timesteps
        target = (int(resumed_from.state["extra"].get("target_timesteps", steps0 + config.timesteps))
                  if resumed_from is not None else steps0 + config.timesteps)
        folder.update(target_timesteps=target, timesteps=steps0)
        callback = ForecastMetricsCallback(run_dir, None if progress_bar else print_every_s, target)
        if resumed_from is not None:
            callback.continue_from(resumed_from.state["extra"].get("metrics_rows", []))
            write_csv_atomic(run_dir / "metrics.csv", callback.rows)
            write_json_atomic(run_dir / "metrics.json", callback.rows)
        checkpoints = CheckpointCallback(folder, every, callback, {"target_timesteps": target}, resumed_from)
        try:
            if target > steps0:
                model.learn(target - steps0, callback=CallbackList([callback, checkpoints]), progress_bar=progress_bar,
                            tb_log_name="run", reset_num_timesteps=steps0 == 0)
            state = "completed"
        except KeyboardInterrupt:
            state = "interrupted"
        with signals_deferred():
            if state == "interrupted" and checkpoints.last is not None:
                snapshot = checkpoints.last  # the last rollout boundary: weights, optimizer and counters agree
                restore(model, snapshot)
            else:
                snapshot = capture(model, {"target_timesteps": target, "metrics_rows": list(callback.rows)})
            wall = time.time() - t0
            folder.save(snapshot, final=state == "completed")
            try:
                save_model_atomic(model, run_dir / "model.zip")
            except OSError as exc:
                raise CheckpointWriteError(exc.errno, f"could not write {run_dir / 'model.zip'} (SB3's copy; the "
                                           f"checkpoint was saved) ({exc.strerror or exc})") from exc
            folder.finish(state, timesteps=int(model.num_timesteps), checkpoint_step=int(model.num_timesteps),
                          wall_s=round(wall, 1), steps_per_s=round((model.num_timesteps - steps0) / max(wall, 1e-9), 1))
    except KeyboardInterrupt:
        if state == "running":  # during set-up: nothing trained yet
            state = "interrupted"
            with contextlib.suppress(OSError):
                folder.finish("interrupted")
        raise
    except Exception as exc:
        if folder.record.get("status") == "running":
            with contextlib.suppress(OSError):
                folder.finish("failed", error=f"{type(exc).__name__}: {exc}")
        raise
    finally:
        if vec_env is not None:
            vec_env.close()
    if state == "interrupted":
        raise KeyboardInterrupt(f"training interrupted; partial run saved in {run_dir} (resume: forl-ma train --resume {run_dir})")
    return run_dir


def resume(run_dir: str | Path, **train_kwargs) -> Path:
    """Continue the unfinished run in ``run_dir`` to its target step count, from its last
    checkpoint, with the same config and metrics file (see :func:`train`).

    What is and is not identical to an uninterrupted run: the steps, the config, the metrics
    rows up to the checkpoint and the model, optimizer, counters and RNG states at the
    checkpoint are exactly those of the uninterrupted run. The envs' state at the checkpoint is
    not stored: the resumed run resets its envs (seeded with ``seed + step``), so episodes
    restart there and the training after the checkpoint follows another (but, in one thread and
    one process, deterministic) trajectory. Steps after the last checkpoint are redone.
    """
    config = read_run_config(run_dir)
    return train(config, run_dir, resume=True, **train_kwargs)


def finetune(
    run_dir: str | Path,
    out_dir: str | Path,
    timesteps: int,
    env_kwargs: dict | None = None,
    overrides: dict | None = None,
    trust_pickle: bool = False,
    **train_kwargs,
) -> Path:
    """Continue training the run in ``run_dir`` for ``timesteps`` more steps under changed env
    options (e.g. GLOSA vehicles active, paper section 5: the agent's own forecasts now change
    the dynamics P → P') or changed FoRL weights (``overrides={"kappa": 0.2}``; ``lam`` and
    ``beta`` also reach the loaded model). Horizon, method and network cannot change.

    The new run's ``config.json`` records ``init_from`` and the merged settings.
    """
    overrides = dict(overrides or {})
    frozen = {"horizon", "method", "algo", "net_arch", "env", "feedback"} & set(overrides)
    if frozen:
        raise ValueError(f"fine-tuning cannot change {sorted(frozen)} (the model's spaces depend on them)")
    config, model = load_run(run_dir, trust_pickle=trust_pickle)
    new = dataclasses.replace(config, env_kwargs={**config.env_kwargs, **(env_kwargs or {})}, timesteps=int(timesteps),
                              init_from=str(run_dir), **overrides)
    _apply_forl_weights(model, new)
    return train(new, out_dir, model=model, **train_kwargs)


def read_run_config(run_dir: str | Path, trust_pickle: bool = False) -> TrainConfig:
    """The :class:`TrainConfig` in ``run_dir/config.json``, checked before use.

    Raises:
        FileNotFoundError: no ``config.json``.
        ValueError: not a JSON object, NaN/inf anywhere, or env options that would make the
            simulator write files (``sumo_args`` outputs, ``additional_files``) unless
            ``trust_pickle`` (the caller trusts the folder).
    """
    path = Path(run_dir) / "config.json"
    if not path.is_file():
        raise FileNotFoundError(f"{run_dir} is not a run folder (no config.json)")
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path} is not valid JSON: {exc}") from None
    if not isinstance(data, dict) or not data:
        raise ValueError(f"{path} must hold a non-empty JSON object")
    require_finite(str(path), data)
    unsafe = unsafe_env_options(data.get("env_kwargs") or {})
    if unsafe and not trust_pickle:
        raise ValueError(f"{path} sets env options that make the simulator write or read extra files "
                         f"({', '.join(unsafe)}); refusing them from a run folder (pass --trust-pickle if you trust it)")
    return TrainConfig.from_dict(data)


def load_run(run_dir: str | Path, device: str = "cpu", trust_pickle: bool = False):
    """Return ``(config, model)`` of a run folder, without running any code stored in it.

    The model is rebuilt from ``config.json`` and the spaces stored with the latest checkpoint
    (``checkpoints/latest.json``), then its safetensors weights are loaded. A folder with only
    an SB3 ``model.zip`` (made elsewhere or by an older forl-ma) is read only with
    ``trust_pickle=True``, since reading it unpickles its contents.

    Raises:
        FileNotFoundError: not a run folder.
        UntrustedPickleError: only a ``model.zip`` and ``trust_pickle`` is False.
    """
    run_dir = Path(run_dir)
    config = read_run_config(run_dir, trust_pickle=trust_pickle)
    checkpoint = latest_checkpoint(run_dir)
    if checkpoint is not None:
        model = load_checkpoint(checkpoint, lambda env: build_model(config, env))
        model.policy.to(device)
        return config, model
    if (run_dir / "model.zip").exists():
        return config, load_sb3_zip(run_dir / "model.zip", model_class(config), trust_pickle=trust_pickle, device=device)
    raise FileNotFoundError(f"{run_dir} is not a run folder (needs config.json and checkpoints/latest.json)")
