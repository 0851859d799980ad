"""Training-time logging of what FoRL is about: r_env, r_pred, IF(h) and policy entropy.

SB3's own ``rollout/ep_rew_mean`` is the *shaped* return r* = r_env + r_pred; this callback logs
the two parts separately (``forl/ep_r_env``, ``forl/ep_r_pred``, means over the last 100
episodes), the Internal Forecast accuracy ``forl/IF_h`` (discrete, share of exact windows) or
``forl/ERR_h`` (continuous, Σ‖Â − A‖₂) over the windows closed during the last rollout, and the
executed head's entropy (``train/entropy_executed``, from the FoRL trainers). Each rollout
appends one row to ``metrics.csv``/``metrics.json`` in the run folder (rewritten atomically)
and, when there is no progress bar, prints one line with steps/s.

What a row describes: the row of step S is written after the policy update that follows the
rollout ending at step S, so ``timesteps`` counts the steps the policy has been trained on and
the ``train/*`` values (``entropy_executed``, ``entropy_loss``, ``forecast_loss``) are those of
that update. ``ep_r_env``/``ep_r_pred``/``ep_len`` (means over the last 100 training episodes)
and ``IF_h``/``ERR_h`` (windows closed in that rollout) are measured on the rollout itself,
i.e. on the stochastic policy *before* that update: training curves, not a score of the
final policy. The trained policy's score is an evaluation (:func:`forl_ma.runs.evaluation.evaluate_policy`),
which a sweep trial runs after training (:mod:`forl_ma.sweeps`).

A per-rollout hook ``on_rollout(row)`` is called after each row is written (Ray Tune reports
through it). It may raise :class:`StopTraining` to end the run cleanly at the next step: the
run is then saved at that rollout boundary with status ``"stopped"``; so does a set ``stop``
event (both work when :func:`~forl_ma.runs.training.train` runs outside the main thread,
where signals do not reach it).
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Callable
from pathlib import Path

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from forl_ma.forl.outcomes import ForecastStats
from forl_ma.utils import write_csv_atomic, write_json_atomic

__all__ = ["ForecastMetricsCallback", "RolloutHook", "StopTraining", "format_progress"]

#: called with each metrics row (a dict, see the module docstring) once it is written
RolloutHook = Callable[[dict], None]


class StopTraining(Exception):
    """Raised by an ``on_rollout`` hook to end training cleanly (status ``"stopped"``, the
    run saved at the last rollout boundary, resumable like an interrupted run)."""


class ForecastMetricsCallback(BaseCallback):
    """Log r_env / r_pred / IF(h) per rollout; optionally keep metrics files in ``run_dir``.

    Args:
        run_dir: folder for ``metrics.csv`` and ``metrics.json`` (None: log only).
        print_every_s: print a progress line at most this often [wall s]; None to stay quiet.
        total_timesteps: for the progress line's "x / total".
        on_rollout: called with each row after it is written; may raise :class:`StopTraining`.
        stop: when set (by any thread), training stops at the next step.
    """

    def __init__(
        self,
        run_dir: str | Path | None = None,
        print_every_s: float | None = None,
        total_timesteps: int | None = None,
        on_rollout: RolloutHook | None = None,
        stop: threading.Event | None = None,
    ):
        super().__init__()
        self.run_dir = Path(run_dir) if run_dir is not None else None
        self.print_every_s = print_every_s
        self.total_timesteps = total_timesteps
        self.on_rollout = on_rollout
        self.stop = stop
        self.rows: list[dict] = []
        #: True once a hook raised StopTraining or ``stop`` was set while training ran
        self.stop_requested = False
        self._pending: dict | None = None  # the row of the last rollout, until its update is done

    def _on_training_start(self) -> None:
        n = self.training_env.num_envs
        self._ep_env = np.zeros(n)
        self._ep_pred = np.zeros(n)
        self._done_env: deque[float] = deque(maxlen=100)
        self._done_pred: deque[float] = deque(maxlen=100)
        self._done_len: deque[int] = deque(maxlen=100)
        last = self.rows[-1] if self.rows else {}  # a resumed run continues its rows' counts
        self._episodes = int(last.get("episodes", 0))
        self._t0 = time.time() - float(last.get("wall_s", 0.0))
        self._last_print = 0.0
        self._reset_window()

    def continue_from(self, rows: list[dict]) -> None:
        """Resume: keep the ``rows`` written so far; episodes and wall time count on from the last."""
        self.rows = [dict(r) for r in rows]

    def _reset_window(self) -> None:
        self._forecast = ForecastStats()
        self._rollout_t0 = time.time()
        self._rollout_steps0 = self.num_timesteps

    def _on_rollout_start(self) -> None:
        self._emit_pending()  # the previous rollout's update is done
        self._reset_window()

    def _on_training_end(self) -> None:
        self._emit_pending()

    def _on_step(self) -> bool:
        if self.stop is not None and self.stop.is_set():
            self.stop_requested = True
        if self.stop_requested:
            return False
        infos = self.locals["infos"]
        rewards = self.locals["rewards"]
        for i, info in enumerate(infos):
            if info.get("dead"):
                continue
            self._ep_env[i] += info.get("r_env", rewards[i])
            self._ep_pred[i] += info.get("r_pred", 0.0)
            self._forecast.add_info(info)
            if "episode" in info:
                self._done_env.append(self._ep_env[i])
                self._done_pred.append(self._ep_pred[i])
                self._done_len.append(info["episode"]["l"])
                self._episodes += 1
                self._ep_env[i] = 0.0
                self._ep_pred[i] = 0.0
        return True

    def _on_rollout_end(self) -> None:
        now = time.time()
        row: dict = {
            "timesteps": self.num_timesteps,
            "wall_s": round(now - self._t0, 2),
            "steps_per_s": round((self.num_timesteps - self._rollout_steps0) / max(now - self._rollout_t0, 1e-9), 1),
            "episodes": self._episodes,
        }
        if self._done_env:
            row["ep_r_env"] = float(np.mean(self._done_env))
            row["ep_r_pred"] = float(np.mean(self._done_pred))
            row["ep_len"] = float(np.mean(self._done_len))
        for h, rate in self._forecast.rates().items():
            row[f"{self._forecast.prefix}_{h}"] = rate
        for key, value in row.items():
            if key != "timesteps":
                self.logger.record(f"forl/{key}", value)
        self._pending = row

    def _emit_pending(self) -> None:
        """Complete the pending row with the update's ``train/*`` values, write it, call the hook."""
        row, self._pending = self._pending, None
        if row is None:
            return
        now = time.time()
        row["wall_s"] = round(now - self._t0, 2)
        train_values = self.model.logger.name_to_value
        for key in ("train/entropy_executed", "train/entropy_loss", "train/forecast_loss"):
            if key in train_values:
                row[key.split("/", 1)[1]] = float(train_values[key])
        self.rows.append(row)
        if self.run_dir is not None:
            write_csv_atomic(self.run_dir / "metrics.csv", self.rows)
            write_json_atomic(self.run_dir / "metrics.json", self.rows)
        if self.print_every_s is not None and now - self._last_print >= self.print_every_s:
            self._last_print = now
            print(format_progress(row, self.total_timesteps), flush=True)
        if self.on_rollout is not None:
            try:
                self.on_rollout(dict(row))
            except StopTraining:
                self.stop_requested = True


def format_progress(row: dict, total: int | None) -> str:
    """One progress line: steps, steps/s, r_env, r_pred and the longest IF/ERR horizon."""
    parts = [f"steps {row['timesteps']:,}" + (f"/{total:,}" if total else ""), f"{row['steps_per_s']:.0f} steps/s"]
    if "ep_r_env" in row:
        parts.append(f"r_env {row['ep_r_env']:.1f}")
        parts.append(f"r_pred {row['ep_r_pred']:.2f}")
    forecast_keys = [k for k in row if k.startswith(("IF_", "ERR_"))]
    if forecast_keys:
        k = forecast_keys[-1]
        parts.append(f"{k.replace('_', '(')}) {100 * row[k]:.1f}%" if k.startswith("IF") else f"{k} {row[k]:.3f}")
    return " | ".join(parts)
