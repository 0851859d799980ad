"""Training runs: a :class:`~forl_ma.runs.config.RunConfig` in, a run folder that is never half-written out.

A run folder holds ``config.json`` (the exact, resolved :class:`~forl_ma.runs.config.RunConfig`,
env spec included, so :func:`load_run` rebuilds the same env in a new process), ``run.json``
(status, pid, host, heartbeat, timesteps, steps/s, command), ``metrics.csv``/``metrics.json``
(one row per rollout, see :class:`~forl_ma.runs.callbacks.ForecastMetricsCallback`), ``tb/``
(TensorBoard), ``checkpoints/`` (the model in a format that cannot run code: safetensors + JSON,
see :mod:`forl_ma.runs.checkpoint`; written every ``checkpoint_every`` steps and at the end) and
``model.zip`` (SB3's own format, for SB3 users; never read by forl-ma unless trusted). See
:mod:`forl_ma.runs.run_folder` for locking, status and the layout. Every file is written to a
temporary name and renamed, so an interrupted run (Ctrl-C or SIGTERM) leaves complete files
only: ``run.json`` then says ``"status": "interrupted"`` and the last checkpoint holds the
policy as it was at the last rollout boundary; :func:`resume` continues it.

Methods (paper section 4): see :mod:`forl_ma.runs.config`. On an env that reports action
masks (``action_masking``, :mod:`forl_ma.agents.masking`) method ``ppo`` trains sb3-contrib's
``MaskablePPO`` and the FoRL methods mask their executed slot; see :func:`model_class`.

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
import sys
import threading
import time
from collections.abc import Sequence
from pathlib import Path

import torch as th
from sb3_contrib import MaskablePPO
from stable_baselines3 import A2C, PPO
from stable_baselines3.common.callbacks import CallbackList

from forl_ma.agents.forl_ppo import FoRLA2C, FoRLPPO
from forl_ma.agents.vec_env import ParallelVecEnv
from forl_ma.baselines.exforl import ExFoRLPolicy
from forl_ma.baselines.terl import TERLRewardVecEnv
from forl_ma.envs.spec import build_env
from forl_ma.runs.callbacks import ForecastMetricsCallback, RolloutHook
from forl_ma.runs.checkpoint import capture, load_checkpoint, load_sb3_zip, read_snapshot, read_state, restore
from forl_ma.runs.config import RunConfig, load_config
from forl_ma.runs.run_folder import (
    CheckpointCallback,
    CheckpointWriteError,
    RunFolder,
    latest_checkpoint,
    signals_as_interrupt,
    signals_deferred,
    unsafe_env_options,
)
from forl_ma.runs.teams import (
    Team,
    TeamPlan,
    is_team_run,
    load_team,
    plan_team,
    team_vec_env,
    train_team_in,
    write_grouping,
)
from forl_ma.utils import write_csv_atomic, write_json_atomic

__all__ = [
    "RunConfig",
    "build_vec_env",
    "build_model",
    "model_class",
    "train",
    "resume",
    "finetune",
    "load_run",
    "read_run_config",
    "save_model_atomic",
    "CHECKPOINT_EVERY",
]


def build_vec_env(config: RunConfig, plan: TeamPlan | None = None) -> ParallelVecEnv | TERLRewardVecEnv:
    """``config.algo.n_envs`` copies of ``build_env(config.env)`` (in worker processes when
    ``config.algo.subprocess``); ``config`` should be :meth:`~RunConfig.resolved`. A one-group
    ``plan`` with partners (:func:`~forl_ma.runs.teams.plan_team`) gets them in the vec env.
    Method ``terl``: wrapped in TERL's reward shaping
    (:class:`~forl_ma.baselines.terl.TERLRewardVecEnv`)."""
    if plan is not None and not plan.is_default:
        return team_vec_env(config, plan)
    make = functools.partial(build_env, config.env)
    vec_env = ParallelVecEnv([make] * int(config.algo.n_envs or 1), subprocess=bool(config.algo.subprocess))
    return TERLRewardVecEnv(vec_env, config.terl, seed=config.algo.seed) if config.method == "terl" else vec_env


def model_class(config: RunConfig, masked: bool = False):
    """SB3's PPO/A2C for method ``ppo`` (sb3-contrib's ``MaskablePPO`` when ``masked``: the env
    reports action masks); FoRLPPO/FoRLA2C for the FoRL methods (they honour masks themselves).

    Raises:
        ValueError: plain A2C on a masked env (sb3-contrib has no masked A2C).
    """
    if not config.forl:
        if config.algo.algo == "ppo":
            return MaskablePPO if masked else PPO
        if masked:
            raise ValueError(
                "the env reports action masks, which plain A2C cannot honour (sb3-contrib has no masked A2C); "
                "use algo 'ppo' (MaskablePPO) or a FoRL method (FoRL-A2C honours masks)"
            )
        return A2C
    return FoRLPPO if config.algo.algo == "ppo" else FoRLA2C


def build_model(config: RunConfig, vec_env, tensorboard_log: str | None = None, masked: bool | None = None):
    """The learner of ``config`` on ``vec_env``: its SB3 options, network and seed; the FoRL
    learners also get L, β (``config.forecast``), λ and the entropy heads (``config.loss``).
    ``masked`` (default: ``vec_env.action_masking``) picks the masked plain learner."""
    masked = bool(getattr(vec_env, "action_masking", False)) if masked is None else masked
    common = dict(
        seed=config.algo.seed,
        policy_kwargs=dict(net_arch=list(config.algo.net_arch)),
        tensorboard_log=tensorboard_log,
        **config.algo.kwargs,
    )
    if not config.forl:
        return model_class(config, masked)("MlpPolicy", vec_env, **common)
    if config.method == "exforl":  # the forecasts come from a separate network (forl_ma.baselines.exforl)
        common["policy_kwargs"]["horizon"] = config.forecast.horizon
    return model_class(config, masked)(
        ExFoRLPolicy if config.method == "exforl" else "MlpPolicy",
        vec_env,
        horizon=config.forecast.horizon,
        lam=config.loss.lam,
        beta=config.forecast.beta,
        entropy_heads=config.loss.entropy_heads,
        **common,
    )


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


def _apply_forl_weights(model, config: RunConfig) -> None:
    """Set the loss-side FoRL settings (λ, β, entropy heads) of a loaded model (or of each
    model of a :class:`~forl_ma.runs.teams.Team`) from ``config``."""
    if isinstance(model, Team):
        for m in model.models.values():
            _apply_forl_weights(m, config)
        return
    if config.forl:
        model.lam, model.forecast_beta, model.entropy_heads = (
            config.loss.lam,
            config.forecast.beta,
            config.loss.entropy_heads,
        )


def train(
    config: RunConfig,
    run_dir: str | Path,
    progress_bar: bool | None = None,
    print_every_s: float | None = 30.0,
    model=None,
    *,
    overwrite: bool = False,
    resume: bool = False,
    checkpoint_every: int | None = None,
    on_rollout: RolloutHook | None = None,
    stop: threading.Event | None = None,
    command: Sequence[str] | None = None,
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
        config: the run (validated when built; the env's defaults are filled in with
            :meth:`RunConfig.resolved` and the result is saved as ``config.json``).
        progress_bar: SB3's tqdm/rich bar (steps/s); default when stdout is a terminal.
        print_every_s: progress lines when there is no bar.
        model: continue training this model (fine-tuning) instead of building a new one.
        overwrite: delete what ``run_dir`` holds first.
        resume: ``run_dir`` must hold an unfinished run; it is continued.
        checkpoint_every: steps between periodic checkpoints (default: the value the run was
            started with, else :data:`CHECKPOINT_EVERY`).
        on_rollout: called with each metrics row (``timesteps``, ``ep_r_env``, ``ep_r_pred``,
            ``IF_h`` ..., see :mod:`forl_ma.runs.callbacks`) after the rollout's update, once
            the row is written; raising :class:`~forl_ma.runs.callbacks.StopTraining` stops
            the run cleanly.
        stop: an event another thread may set to stop the run cleanly. A stopped run (hook or
            event; also outside the main thread, where signals do not reach ``train``) is
            saved at its last rollout boundary with status ``"stopped"`` (checkpoint and
            ``model.zip`` loadable) and ``train`` returns; it is resumable like an interrupted run.
        command: the command line recorded in ``run.json`` for this start (default: this
            process's ``sys.argv``; callers that run ``train`` inside another program — a sweep
            trial, a Ray worker — pass the command that reruns the run).
    Returns:
        the run folder.
    Raises:
        FileExistsError / RunLockedError: ``run_dir`` is not acceptable or is being written.
        CheckpointWriteError: the final save failed (the last periodic checkpoint is kept).
        KeyboardInterrupt: after Ctrl-C / SIGTERM, once the run folder is closed.
    """
    if not isinstance(config, RunConfig):
        raise TypeError(f"train needs a RunConfig, got {type(config).__name__}")
    config = config.resolved()
    run_dir = Path(run_dir)
    config_dict = config.to_dict()
    plan = plan_team(config)  # partners and groups checked against the env before the folder is touched
    argv = list(sys.argv if command is None else command)
    if plan.grouped and (on_rollout is not None or stop is not None):
        raise ValueError(
            "on_rollout and stop are not supported yet for runs with several groups "
            f"(groups: {sorted(plan.groups)}); train one group per run to use them"
        )
    with signals_as_interrupt():
        folder = RunFolder.open(run_dir, config_dict, overwrite=overwrite, resume=resume)
        with folder:
            if plan.grouped:
                return _train_team(folder, config, plan, progress_bar, print_every_s, model, checkpoint_every, argv)
            return _train_in(
                folder,
                config,
                progress_bar,
                print_every_s,
                model,
                checkpoint_every,
                plan,
                on_rollout=on_rollout,
                stop=stop,
                command=argv,
            )


def _train_team(
    folder: RunFolder,
    config: RunConfig,
    plan: TeamPlan,
    progress_bar,
    print_every_s,
    model,
    checkpoint_every,
    command: list[str],
) -> Path:
    """The grouped branch of :func:`train`: one model per group (:func:`~forl_ma.runs.teams.train_team_in`)."""
    run_dir = folder.path
    th.set_num_threads(config.algo.torch_threads)
    if progress_bar is None:
        progress_bar = sys.stdout.isatty()
    every = int(checkpoint_every or folder.record.get("checkpoint_every") or CHECKPOINT_EVERY)
    if folder.mode == "new":
        write_json_atomic(run_dir / "config.json", config.to_dict())
    folder.start(command=command, checkpoint_every=every, from_step=0)
    t0 = time.time()
    with _finished_on_error(folder):
        state = train_team_in(
            folder, config, plan, build_model, save_model_atomic, progress_bar, print_every_s, model, every
        )
        with signals_deferred():
            folder.finish(state, wall_s=round(time.time() - t0, 1))
    _raise_if_interrupted(state, run_dir)
    return run_dir


@contextlib.contextmanager
def _finished_on_error(folder: RunFolder):
    """Record a run that an error or Ctrl-C ends before it recorded its own end: status
    ``"interrupted"`` for KeyboardInterrupt, ``"failed"`` with the error otherwise (re-raised)."""
    try:
        yield
    except KeyboardInterrupt:
        if folder.record.get("status") == "running":  # e.g. during set-up: nothing trained yet
            with contextlib.suppress(OSError):
                folder.finish("interrupted")
        raise
    except Exception as exc:
        if folder.record.get("status") == "running":
            with contextlib.suppress(OSError):
                folder.finish("failed", error=f"{type(exc).__name__}: {exc}")
        raise


def _raise_if_interrupted(state: str, run_dir: Path) -> None:
    """Ctrl-C during training: the run was saved; tell the caller how to resume it."""
    if state == "interrupted":
        raise KeyboardInterrupt(
            f"training interrupted; partial run saved in {run_dir} (resume: forl-ma train --resume {run_dir})"
        )


def _train_in(
    folder: RunFolder,
    config: RunConfig,
    progress_bar,
    print_every_s,
    model,
    checkpoint_every,
    plan: TeamPlan | None = None,
    on_rollout: RolloutHook | None = None,
    stop: threading.Event | None = None,
    command: list[str] | None = None,
) -> Path:
    run_dir = folder.path
    th.set_num_threads(config.algo.torch_threads)
    if progress_bar is None:
        progress_bar = sys.stdout.isatty()
    record = folder.record
    every = int(checkpoint_every or record.get("checkpoint_every") or CHECKPOINT_EVERY)
    if folder.mode == "new":
        write_json_atomic(run_dir / "config.json", config.to_dict())
    if plan is not None and not plan.is_default:
        write_grouping(run_dir, plan)
    if isinstance(model, Team):
        model = model.single()
    checkpoint = folder.latest() if folder.mode == "resume" else None
    state = "running"
    folder.start(
        command=sys.argv if command is None else command,
        checkpoint_every=every,
        from_step=0 if checkpoint is None else int(checkpoint.name),
    )
    t0 = time.time()
    vec_env = None
    try:
        with _finished_on_error(folder):
            resumed_from = None
            vec_env = build_vec_env(config) if plan is None or plan.is_default else build_vec_env(config, plan)
            if checkpoint is not None:
                resumed_from = read_snapshot(checkpoint)
                masked = bool(getattr(vec_env, "action_masking", False))
                model = load_checkpoint(
                    checkpoint, lambda env: build_model(config, env, tensorboard_log=str(run_dir / "tb"), masked=masked)
                )
                model.set_env(vec_env)
                vec_env.seed(config.algo.seed + model.num_timesteps)  # episodes restart here (env state is not stored)
            elif model is None and folder.mode == "resume" and config.init_from:
                _, model = load_run(config.init_from)  # a fine-tuning run killed before its first checkpoint
                _apply_forl_weights(model, config)
            if model is None:
                model = build_model(config, vec_env, tensorboard_log=str(run_dir / "tb"))
            elif checkpoint is None:
                model.set_env(vec_env)
            steps0 = model.num_timesteps
            target = (
                int(resumed_from.state["extra"].get("target_timesteps", steps0 + config.timesteps))
                if resumed_from is not None
                else steps0 + config.timesteps
            )
            folder.update(target_timesteps=target, timesteps=steps0)
            callback = ForecastMetricsCallback(
                run_dir, None if progress_bar else print_every_s, target, on_rollout=on_rollout, stop=stop
            )
            if resumed_from is not None:
                callback.continue_from(resumed_from.state["extra"].get("metrics_rows", []))
                write_csv_atomic(run_dir / "metrics.csv", callback.rows)
                write_json_atomic(run_dir / "metrics.json", callback.rows)
            checkpoints = CheckpointCallback(folder, every, callback, {"target_timesteps": target}, resumed_from)
            try:
                if target > steps0:
                    model.learn(
                        target - steps0,
                        callback=CallbackList([callback, checkpoints]),
                        progress_bar=progress_bar,
                        tb_log_name="run",
                        reset_num_timesteps=steps0 == 0,
                    )
                # SB3's learn returns early only when a callback asked it to (the hook or the event)
                state = "stopped" if callback.stop_requested and model.num_timesteps < target else "completed"
            except KeyboardInterrupt:
                state = "interrupted"
            with signals_deferred():
                if state in ("interrupted", "stopped") and checkpoints.last is not None:
                    snapshot = checkpoints.last  # the last rollout boundary: weights, optimizer and counters agree
                    restore(model, snapshot)
                else:
                    snapshot = capture(model, {"target_timesteps": target, "metrics_rows": list(callback.rows)})
                wall = time.time() - t0
                folder.save(snapshot, final=state == "completed")
                try:
                    save_model_atomic(model, run_dir / "model.zip")
                except OSError as exc:
                    raise CheckpointWriteError(
                        exc.errno,
                        f"could not write {run_dir / 'model.zip'} (SB3's copy; the "
                        f"checkpoint was saved) ({exc.strerror or exc})",
                    ) from exc
                folder.finish(
                    state,
                    timesteps=int(model.num_timesteps),
                    checkpoint_step=int(model.num_timesteps),
                    wall_s=round(wall, 1),
                    steps_per_s=round((model.num_timesteps - steps0) / max(wall, 1e-9), 1),
                )
    finally:
        if vec_env is not None:
            vec_env.close()
    _raise_if_interrupted(state, run_dir)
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
    glosa: dict | None = None,
    trust_pickle: bool = False,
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
        trust_pickle: read a run that has only SB3's pickled ``model.zip`` (see :func:`load_run`).
    Returns:
        the new run folder, whose ``config.json`` records ``init_from``.
    """
    config, model = load_run(run_dir, trust_pickle=trust_pickle)
    env_kwargs = dict(env_kwargs or {})
    if "glosa" in env_kwargs:
        glosa = {**env_kwargs.pop("glosa"), **(glosa or {})}
    new = config.with_overrides(**(overrides or {}))
    env = new.env.replace(kwargs=env_kwargs, **({"glosa": glosa} if glosa is not None else {}))
    new = dataclasses.replace(new, env=env, timesteps=int(timesteps), init_from=str(run_dir))
    _apply_forl_weights(model, new)
    return train(new, out_dir, model=model, **train_kwargs)


def read_run_config(run_dir: str | Path, trust_pickle: bool = False) -> RunConfig:
    """The :class:`~forl_ma.runs.config.RunConfig` in ``run_dir/config.json``, checked before use.

    Raises:
        FileNotFoundError: no ``config.json``.
        ConfigError: empty, not JSON, not a valid config (types, ranges, known keys, NaN/inf).
        ValueError: env options that would make the simulator write or read extra files
            (``sumo_args`` outputs, ``additional_files``) unless ``trust_pickle`` (the caller
            trusts the folder).
    """
    path = Path(run_dir) / "config.json"
    if not path.is_file():
        raise FileNotFoundError(f"{run_dir} is not a run folder (no config.json)")
    config = load_config(path)
    unsafe = unsafe_env_options(dict(config.env.kwargs))
    unsafe += [f"partners.{a} (an SB3 .zip)" for a, spec in (config.partners or {}).items() if spec.endswith(".zip")]
    if unsafe and not trust_pickle:
        raise ValueError(
            f"{path} sets env options that make the simulator write or read extra files "
            f"({', '.join(unsafe)}); refusing them from a run folder (pass --trust-pickle if you trust it)"
        )
    return config


def load_run(run_dir: str | Path, device: str = "cpu", trust_pickle: bool = False):
    """Return ``(config, model)`` of a run folder, without running any code stored in it.

    A team run (partners or groups: ``grouping.json``) gives a :class:`~forl_ma.runs.teams.Team`
    as the model: ``{agent: model}`` of its groups, with ``Team.policies(env)`` adding the partners.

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
    if is_team_run(run_dir):
        return config, load_team(run_dir, config, build_model, device=device)
    checkpoint = latest_checkpoint(run_dir)
    if checkpoint is not None:
        masked = read_state(checkpoint)["class"] == MaskablePPO.__name__
        model = load_checkpoint(checkpoint, lambda env: build_model(config, env, masked=masked))
        model.policy.to(device)
        return config, model
    if (run_dir / "model.zip").exists():
        return config, load_sb3_zip(
            run_dir / "model.zip", model_class(config), trust_pickle=trust_pickle, device=device
        )
    raise FileNotFoundError(f"{run_dir} is not a run folder (needs config.json and checkpoints/latest.json)")
