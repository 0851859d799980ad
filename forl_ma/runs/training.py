"""Training runs: a :class:`~forl_ma.runs.config.RunConfig` in, a run folder that is never half-written out.

A run folder holds ``config.json`` (the exact, resolved :class:`~forl_ma.runs.config.RunConfig`,
env spec included, so :func:`load_run` rebuilds the same env in a new process), ``run.json`` (status,
timesteps, steps/s, command), ``metrics.csv``/``metrics.json`` (one row per rollout, see
:class:`~forl_ma.runs.callbacks.ForecastMetricsCallback`), ``tb/`` (TensorBoard) and
``model.zip``. Every file is written to a temporary name and renamed, so an interrupted run (Ctrl-C or
SIGTERM) leaves complete files only: ``run.json`` then says ``"status": "interrupted"`` and
``model.zip`` holds the policy as it was when interrupted.

Methods (paper section 4): see :mod:`forl_ma.runs.config`.

Determinism: a seed fixes the env seeds (env copy i resets with ``seed + i``), the action
sampling and the network initialisation, so two runs with the same config on the same machine
and torch build give the same result in one thread; across machines, torch versions or thread
counts the floating-point order may differ and results drift.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import os
import signal
import sys
import threading
import time
from pathlib import Path

import torch as th
from stable_baselines3 import A2C, PPO

from forl_ma.agents.forl_ppo import FoRLA2C, FoRLPPO
from forl_ma.agents.vec_env import ParallelVecEnv
from forl_ma.envs.spec import build_env
from forl_ma.runs.callbacks import ForecastMetricsCallback
from forl_ma.runs.config import RunConfig, load_config
from forl_ma.utils import write_json_atomic

__all__ = ["RunConfig", "build_vec_env", "build_model", "model_class", "train", "finetune", "load_run",
           "save_model_atomic"]


def build_vec_env(config: RunConfig) -> ParallelVecEnv:
    """``config.algo.n_envs`` copies of ``build_env(config.env)`` (in worker processes when
    ``config.algo.subprocess``); ``config`` should be :meth:`~RunConfig.resolved`."""
    make = functools.partial(build_env, config.env)
    return ParallelVecEnv([make] * int(config.algo.n_envs or 1), subprocess=bool(config.algo.subprocess))


def model_class(config: RunConfig):
    """SB3's PPO/A2C for method ``ppo``; FoRLPPO/FoRLA2C for the FoRL methods."""
    if not config.forl:
        return PPO if config.algo.algo == "ppo" else A2C
    return FoRLPPO if config.algo.algo == "ppo" else FoRLA2C


def build_model(config: RunConfig, vec_env, tensorboard_log: str | None = None):
    """The learner of ``config`` on ``vec_env``: its SB3 options, network and seed; the FoRL
    learners also get L, β (``config.forecast``), λ and the entropy heads (``config.loss``)."""
    common = dict(seed=config.algo.seed, policy_kwargs=dict(net_arch=list(config.algo.net_arch)),
                  tensorboard_log=tensorboard_log, **config.algo.kwargs)
    if not config.forl:
        return model_class(config)("MlpPolicy", vec_env, **common)
    return model_class(config)("MlpPolicy", vec_env, horizon=config.forecast.horizon, lam=config.loss.lam,
                               beta=config.forecast.beta, entropy_heads=config.loss.entropy_heads, **common)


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
    config: RunConfig,
    run_dir: str | Path,
    progress_bar: bool | None = None,
    print_every_s: float | None = 30.0,
    model=None,
) -> Path:
    """Train one run into ``run_dir`` (created; an existing ``model.zip`` there is an error).

    Args:
        config: the run (validated when built; the env's defaults are filled in with
            :meth:`RunConfig.resolved` and the result is saved as ``config.json``).
        progress_bar: SB3's tqdm/rich bar (steps/s); default when stdout is a terminal.
        print_every_s: progress lines when there is no bar.
        model: continue training this model (fine-tuning) instead of building a new one.
    Returns:
        the run folder.
    """
    if not isinstance(config, RunConfig):
        raise TypeError(f"train needs a RunConfig, got {type(config).__name__}")
    config = config.resolved()
    run_dir = Path(run_dir)
    if (run_dir / "model.zip").exists():
        raise FileExistsError(f"{run_dir} already holds a trained model; choose another --out")
    run_dir.mkdir(parents=True, exist_ok=True)
    th.set_num_threads(config.algo.torch_threads)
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
    glosa: dict | None = None,
    **train_kwargs,
) -> Path:
    """Continue training the run in ``run_dir`` for ``timesteps`` more steps under changed env
    options or GLOSA vehicles (paper section 5: the agent's own forecasts now change the
    dynamics P → P') or changed FoRL weights.

    Args:
        env_kwargs: env options merged into the run's (a ``"glosa"`` key is moved into
            ``glosa``, as run commands of forl-ma ≤ 0.1 gave it).
        overrides: new values of :data:`~forl_ma.runs.config.FINETUNE_OVERRIDES` (``kappa``,
            ``beta``, ``lam``, ``entropy_heads``); ``lam``, ``beta`` and the entropy heads also
            reach the loaded model. Horizon, method and network cannot change.
        glosa: GLOSA options (replacing the run's).
    Returns:
        the new run folder, whose ``config.json`` records ``init_from``.
    """
    config, model = load_run(run_dir)
    env_kwargs = dict(env_kwargs or {})
    if "glosa" in env_kwargs:
        glosa = {**env_kwargs.pop("glosa"), **(glosa or {})}
    new = config.with_overrides(**(overrides or {}))
    env = new.env.replace(kwargs=env_kwargs, **({"glosa": glosa} if glosa is not None else {}))
    new = dataclasses.replace(new, env=env, timesteps=int(timesteps), init_from=str(run_dir))
    if new.forl:
        model.lam, model.forecast_beta, model.entropy_heads = new.loss.lam, new.forecast.beta, new.loss.entropy_heads
    return train(new, out_dir, model=model, **train_kwargs)


def load_run(run_dir: str | Path, device: str = "cpu"):
    """Return ``(config, model)`` of a finished run folder (``config.json`` validated)."""
    run_dir = Path(run_dir)
    cfg_path, model_path = run_dir / "config.json", run_dir / "model.zip"
    if not cfg_path.exists() or not model_path.exists():
        raise FileNotFoundError(f"{run_dir} is not a run folder (needs config.json and model.zip)")
    config = load_config(cfg_path)
    return config, model_class(config).load(model_path, device=device)
