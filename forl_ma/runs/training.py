"""Training runs: a config dataclass, env factories, and a run folder that is never half-written.

A run folder holds ``config.json`` (the exact :class:`TrainConfig`), ``run.json`` (status,
timesteps, steps/s, command), ``metrics.csv``/``metrics.json`` (one row per rollout, see
:class:`~forl_ma.runs.callbacks.ForecastMetricsCallback`), ``tb/`` (TensorBoard) and
``model.zip``. Every file is written to a temporary name and renamed, so an interrupted run (Ctrl-C or
SIGTERM) leaves complete files only: ``run.json`` then says ``"status": "interrupted"`` and
``model.zip`` holds the policy as it was when interrupted.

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
import signal
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import torch as th
from pettingzoo import ParallelEnv

from forl_ma.runs.callbacks import ForecastMetricsCallback
from forl_ma.agents.forl_ppo import ENTROPY_HEADS, FoRLA2C, FoRLPPO
from forl_ma.forl.wrapper import FoRLWrapper
from forl_ma.agents.vec_env import ParallelVecEnv
from forl_ma.envs.registry import make_parallel_env
from forl_ma.utils import write_json_atomic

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
    """``model.save`` to a temporary zip in the same folder, then rename to ``path``."""
    path = Path(path)
    tmp = path.with_name(f".{path.stem}.tmp.zip")
    model.save(tmp)
    os.replace(tmp, path)
    return path


@contextlib.contextmanager
def _sigterm_as_interrupt():
    """Treat SIGTERM (``kill``, a CI or batch-system stop) like Ctrl-C while training, so the
    run folder is closed properly (model saved, ``run.json`` says "interrupted")."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        raise KeyboardInterrupt(f"signal {signum}")

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def train(
    config: TrainConfig,
    run_dir: str | Path,
    progress_bar: bool | None = None,
    print_every_s: float | None = 30.0,
    model=None,
) -> Path:
    """Train one run into ``run_dir`` (created; an existing ``model.zip`` there is an error).

    Args:
        progress_bar: SB3's tqdm/rich bar (steps/s); default when stdout is a terminal.
        print_every_s: progress lines when there is no bar.
        model: continue training this model (fine-tuning) instead of building a new one.
    Returns:
        the run folder.
    """
    run_dir = Path(run_dir)
    if (run_dir / "model.zip").exists():
        raise FileExistsError(f"{run_dir} already holds a trained model; choose another --out")
    run_dir.mkdir(parents=True, exist_ok=True)
    th.set_num_threads(config.torch_threads)
    if progress_bar is None:
        progress_bar = sys.stdout.isatty()
    write_json_atomic(run_dir / "config.json", config.to_dict())
    status = {"status": "running", "command": sys.argv, "started": time.strftime("%Y-%m-%dT%H:%M:%S")}
    write_json_atomic(run_dir / "run.json", status)
    t0 = time.time()
    vec_env = None
    try:
        vec_env = build_vec_env(config)
        if model is None:
            model = build_model(config, vec_env, tensorboard_log=str(run_dir / "tb"))
        else:
            model.set_env(vec_env)
        steps0 = model.num_timesteps
        callback = ForecastMetricsCallback(run_dir, None if progress_bar else print_every_s, steps0 + config.timesteps)
        try:
            with _sigterm_as_interrupt():
                model.learn(config.timesteps, callback=callback, progress_bar=progress_bar, tb_log_name="run",
                            reset_num_timesteps=steps0 == 0)
            status["status"] = "completed"
        except KeyboardInterrupt:
            status["status"] = "interrupted"
        wall = time.time() - t0
        save_model_atomic(model, run_dir / "model.zip")
        status.update(timesteps=int(model.num_timesteps), wall_s=round(wall, 1),
                      steps_per_s=round((model.num_timesteps - steps0) / max(wall, 1e-9), 1))
        write_json_atomic(run_dir / "run.json", status)
    except Exception as exc:
        if status["status"] == "running":
            status.update(status="failed", error=f"{type(exc).__name__}: {exc}")
            write_json_atomic(run_dir / "run.json", status)
        raise
    finally:
        if vec_env is not None:
            vec_env.close()
    if status["status"] == "interrupted":
        raise KeyboardInterrupt(f"training interrupted; partial run saved in {run_dir}")
    return run_dir


def finetune(
    run_dir: str | Path,
    out_dir: str | Path,
    timesteps: int,
    env_kwargs: dict | None = None,
    overrides: dict | None = None,
    **train_kwargs,
) -> Path:
    """Continue training the run in ``run_dir`` for ``timesteps`` more steps under changed env
    options (e.g. GLOSA vehicles active, paper section 5: the agent's own forecasts now change
    the dynamics P → P') or changed FoRL weights (``overrides={"kappa": 0.2}``; ``lam`` and
    ``beta`` also reach the loaded model). Horizon, method and network cannot change.

    The new run's ``config.json`` records ``init_from`` and the merged settings.
    """
    config, model = load_run(run_dir)
    overrides = dict(overrides or {})
    frozen = {"horizon", "method", "algo", "net_arch", "env", "feedback"} & set(overrides)
    if frozen:
        raise ValueError(f"fine-tuning cannot change {sorted(frozen)} (the model's spaces depend on them)")
    new = dataclasses.replace(config, env_kwargs={**config.env_kwargs, **(env_kwargs or {})}, timesteps=int(timesteps),
                              init_from=str(run_dir), **overrides)
    if config.forl:
        model.lam, model.forecast_beta, model.entropy_heads = new.lam, new.beta, new.entropy_heads
    return train(new, out_dir, model=model, **train_kwargs)


def load_run(run_dir: str | Path, device: str = "cpu"):
    """Return ``(config, model)`` of a finished run folder."""
    run_dir = Path(run_dir)
    cfg_path, model_path = run_dir / "config.json", run_dir / "model.zip"
    if not cfg_path.exists() or not model_path.exists():
        raise FileNotFoundError(f"{run_dir} is not a run folder (needs config.json and model.zip)")
    config = TrainConfig.from_dict(json.loads(cfg_path.read_text()))
    return config, model_class(config).load(model_path, device=device)
