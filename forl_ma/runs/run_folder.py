"""Run folders that survive kills and races: one writer, a live status, periodic checkpoints.

Layout of a run folder (beside ``config.json``, ``metrics.csv``/``.json``, ``tb/``, ``model.zip``)::

    run.lock                      flock'ed by the one process writing the folder
    run.json                      status, pid, host, started, heartbeat, timesteps, target ...
    checkpoints/latest.json       {"step": S, "dir": "000000002048", "final": bool}
    checkpoints/000000002048/     a checkpoint (see forl_ma.runs.checkpoint): policy,
                                  optimizer, counters, RNG states, metrics rows so far

A second writer fails at once (:class:`RunLockedError`). ``run.json``'s heartbeat is
rewritten every :data:`HEARTBEAT_S` seconds by a background thread, so :func:`status` can
tell a live run from a dead one (pid gone, lock free, or heartbeat older than
:data:`STALE_S`). Checkpoints are written to a temporary folder and renamed; ``latest.json``
is switched afterwards, then the older checkpoint is removed, so at every instant the pointer
names a complete checkpoint. Temporary leftovers of a killed writer (``.*.tmp``) are removed
by the next writer that takes the lock.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import shutil
import signal
import socket
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback

from forl_ma.runs.checkpoint import Snapshot, capture, is_checkpoint, restore_rng, write_checkpoint
from forl_ma.utils import write_json_atomic

__all__ = [
    "HEARTBEAT_S",
    "STALE_S",
    "CheckpointCallback",
    "CheckpointWriteError",
    "RunFolder",
    "RunLockedError",
    "latest_checkpoint",
    "signals_as_interrupt",
    "signals_deferred",
    "status",
    "unsafe_env_options",
]

LOCK_FILE = "run.lock"
RUN_FILE = "run.json"
CONFIG_FILE = "config.json"
CHECKPOINTS = "checkpoints"
LATEST = "latest.json"
#: seconds between heartbeats written to ``run.json``
HEARTBEAT_S = 10.0
#: a "running" run whose heartbeat is older than this [s] is dead
STALE_S = 120.0
#: ``run.json`` status values and what :func:`status` reports for them
_FINAL = {
    "completed": "finished",
    "finished": "finished",
    "interrupted": "interrupted",
    "stopped": "stopped",
    "failed": "failed",
}


class RunLockedError(FileExistsError):
    """Another process is writing this run folder."""


class CheckpointWriteError(OSError):
    """Writing a checkpoint failed (disk full, read-only folder); the last good one is kept."""


# ------------------------------------------------------------------------------ SUMO options


#: SUMO options (and prefixes) that make SUMO write or read-and-obey extra files. A config read
#: from a run folder may not set them (``trust_pickle``/``--trust-pickle`` lifts the rule):
#: ``-c`` (a configuration file can name outputs), ``-a`` (additional files can define
#: detectors with output files), ``-l`` (log file), ``-C``/``--save-*`` and ``--write-*``.
_WRITING_SHORT = {"-c", "-a", "-l", "-C"}
_WRITING_WORDS = ("output", "log", "save", "write", "configuration", "additional", "dump", ".file")


def unsafe_env_options(env_kwargs: dict) -> list[str]:
    """The entries of ``env_kwargs`` that could make the simulator write files.

    Looks at ``sumo_args`` (an option is unsafe when it is one of ``-c -a -l -C`` or its long
    name contains ``output``, ``log``, ``save``, ``write``, ``configuration``, ``additional``,
    ``dump`` or ``.file``; ``--opt=value`` forms included) and ``additional_files``.

    Returns:
        human-readable descriptions of the unsafe entries (empty: safe).
    """
    bad: list[str] = []
    args = env_kwargs.get("sumo_args") or []
    if isinstance(args, str):
        args = args.split()
    for arg in args:
        text = str(arg)
        if not text.startswith("-"):
            continue  # a value
        name = text.split("=", 1)[0]
        if name in _WRITING_SHORT or (name.startswith("--") and any(w in name.lower() for w in _WRITING_WORDS)):
            bad.append(f"sumo_args {name}")
    if env_kwargs.get("additional_files"):
        bad.append("additional_files")
    return bad


# ---------------------------------------------------------------------------------- locking


def _lock_path(run_dir: Path) -> Path:
    return run_dir / LOCK_FILE


def _lock_is_free(run_dir: Path) -> bool:
    """True when no process holds the run folder's lock (or it has none)."""
    path = _lock_path(run_dir)
    if not path.exists():
        return True
    fd = os.open(path, os.O_RDONLY | os.O_CLOEXEC)
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except BlockingIOError:
        return False
    finally:
        os.close(fd)
    return True


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return None


def status(run_dir: str | Path) -> str:
    """What became of a run: ``"running"``, ``"finished"``, ``"interrupted"``, ``"stopped"`` (a
    requested stop: :class:`~forl_ma.runs.callbacks.StopTraining` or train's ``stop`` event),
    ``"failed"`` or ``"dead"`` (``run.json`` says running but its process is gone, nobody holds the lock, or the
    heartbeat is older than :data:`STALE_S` seconds).

    Raises:
        FileNotFoundError: when ``run_dir`` has no readable ``run.json``.
    """
    run_dir = Path(run_dir)
    record = _read_json(run_dir / RUN_FILE)
    if not isinstance(record, dict) or "status" not in record:
        raise FileNotFoundError(f"{run_dir} is not a run folder (no readable {RUN_FILE})")
    state = record["status"]
    if state in _FINAL:
        return _FINAL[state]
    if state != "running":
        raise ValueError(f"{run_dir / RUN_FILE} has an unknown status {state!r}")
    if record.get("host") == socket.gethostname():
        pid = record.get("pid")
        if not isinstance(pid, int) or not _pid_alive(pid) or _lock_is_free(run_dir):
            return "dead"
    heartbeat = record.get("heartbeat_unix")
    if not isinstance(heartbeat, (int, float)) or time.time() - heartbeat > STALE_S:
        return "dead"
    return "running"


def latest_checkpoint(run_dir: str | Path) -> Path | None:
    """The checkpoint folder ``checkpoints/latest.json`` names (None when there is none)."""
    root = Path(run_dir) / CHECKPOINTS
    pointer = _read_json(root / LATEST)
    if not isinstance(pointer, dict) or not isinstance(pointer.get("dir"), str):
        return None
    path = root / pointer["dir"]
    if os.sep in pointer["dir"] or pointer["dir"].startswith(".") or not is_checkpoint(path):
        return None
    return path


# ---------------------------------------------------------------------------------- signals


@contextlib.contextmanager
def signals_as_interrupt() -> Iterator[None]:
    """Treat SIGTERM (``kill``, a CI or batch-system stop) like Ctrl-C inside the block, so the
    run folder is closed properly. No-op outside the main thread."""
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


@contextlib.contextmanager
def signals_deferred() -> Iterator[list[int]]:
    """Hold SIGINT/SIGTERM back while the block runs (a final save), so a second Ctrl-C cannot
    leave it half-done. Yields the list of the signals received meanwhile (not re-raised: the
    caller is already finishing)."""
    held: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield held
        return
    previous = {s: signal.signal(s, lambda signum, frame: held.append(signum)) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield held
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


# -------------------------------------------------------------------------------- the folder


def _same_config(run_dir: Path, config: dict) -> bool:
    return _read_json(run_dir / CONFIG_FILE) == json.loads(json.dumps(config))


def _check_out_dir(run_dir: Path, config: dict, overwrite: bool, resume: bool, holding_lock: bool = False) -> str:
    """Decide what to do with ``run_dir`` without touching it: ``"new"`` (absent or empty, or
    ``overwrite``), ``"resume"`` (an unfinished run of the same config). Raises otherwise.
    With ``holding_lock`` (the caller has the folder's lock) a "running" record is dead."""
    if str(run_dir) in ("", "."):
        raise ValueError("the run folder must be named (got the current directory)")
    if run_dir.exists() and not run_dir.is_dir():
        raise FileExistsError(f"{run_dir} exists and is not a folder")
    entries = [p.name for p in run_dir.iterdir()] if run_dir.is_dir() else []
    if not entries or entries == [LOCK_FILE]:
        if resume:
            raise FileNotFoundError(f"{run_dir} holds no run to resume")
        return "new"
    if overwrite and not resume:
        return "new"
    is_run = (run_dir / CONFIG_FILE).is_file() and (run_dir / RUN_FILE).is_file()
    if not is_run:
        raise FileExistsError(
            f"{run_dir} is not empty and is not a run folder; choose another --out "
            "(or --overwrite to delete its contents)"
        )
    if not resume and not _same_config(run_dir, config):
        raise FileExistsError(
            f"{run_dir} holds a run of another config; choose another --out (or --overwrite to replace it)"
        )
    if holding_lock:
        state = _FINAL.get((_read_json(run_dir / RUN_FILE) or {}).get("status"), "dead")
    else:
        state = status(run_dir)
    if state == "finished":
        raise FileExistsError(
            f"{run_dir} already holds a finished run; choose another --out (or --overwrite to replace it)"
        )
    if state == "running":
        raise RunLockedError(
            f"{run_dir} is being written by a running training (pid "
            f"{(_read_json(run_dir / RUN_FILE) or {}).get('pid')})"
        )
    return "resume"


class RunFolder:
    """The one writer's handle on a run folder: lock, ``run.json`` with heartbeat, checkpoints.

    Use :meth:`open`; call :meth:`close` (or use it as a context manager) when done.
    """

    def __init__(self, path: Path, fd: int, mode: str):
        self.path = path
        self.mode = mode  # "new" or "resume"
        self._fd = fd
        self._record: dict = {}
        self._mutex = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    @classmethod
    def open(cls, path: str | Path, config: dict, overwrite: bool = False, resume: bool = False) -> RunFolder:
        """Validate ``path`` for a run of ``config``, then create it and take its lock.

        Args:
            path: the run folder.
            config: the run's config as a JSON-able dict (compared with ``config.json``).
            overwrite: delete whatever ``path`` holds (after taking the lock).
            resume: continue the unfinished run in ``path`` (its own config is used).
        Raises:
            FileExistsError: ``path`` is a file, a non-empty non-run folder, a run of another
                config, or a finished run (without ``overwrite``).
            RunLockedError: another process writes ``path``.
        """
        path = Path(path)
        _check_out_dir(path, config, overwrite, resume)  # before anything is created
        path.mkdir(parents=True, exist_ok=True)
        fd = os.open(_lock_path(path), os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            pid = (_read_json(path / RUN_FILE) or {}).get("pid")
            raise RunLockedError(
                f"{path} is being written by another training (pid {pid}); wait for it or choose another --out"
            ) from None
        try:
            mode = _check_out_dir(path, config, overwrite, resume, holding_lock=True)  # again, under the lock
            if overwrite and not resume:
                for entry in path.iterdir():
                    if entry.name != LOCK_FILE:
                        shutil.rmtree(entry) if entry.is_dir() and not entry.is_symlink() else entry.unlink()
            folder = cls(path, fd, mode)
            folder.remove_temporary()
            if mode == "resume":
                folder._record = _read_json(path / RUN_FILE) or {}
        except BaseException:
            os.close(fd)
            raise
        return folder

    def __enter__(self) -> RunFolder:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def record(self) -> dict:
        """A copy of what ``run.json`` holds."""
        with self._mutex:
            return dict(self._record)

    def remove_temporary(self) -> None:
        """Delete temporary files and folders a killed writer left (names ``.*.tmp``), and
        checkpoints the pointer does not name."""
        keep = latest_checkpoint(self.path)
        for root in (self.path, self.path / CHECKPOINTS):
            if not root.is_dir():
                continue
            for entry in root.iterdir():
                stale = entry.name.startswith(".") and entry.name.endswith(".tmp")
                orphan = root.name == CHECKPOINTS and entry.is_dir() and entry != keep
                if stale or orphan:
                    shutil.rmtree(entry, ignore_errors=True) if entry.is_dir() else entry.unlink(missing_ok=True)

    # ---- run.json
    def update(self, **fields) -> None:
        """Merge ``fields`` into ``run.json`` (with a fresh heartbeat) and write it atomically."""
        with self._mutex:
            self._record.update(fields)
            self._record["heartbeat"] = time.strftime("%Y-%m-%dT%H:%M:%S")
            self._record["heartbeat_unix"] = round(time.time(), 1)
            write_json_atomic(self.path / RUN_FILE, self._record)

    def start(self, **fields) -> None:
        """Mark the run as running (pid, host, start time) and start the heartbeat thread."""
        now = time.strftime("%Y-%m-%dT%H:%M:%S")
        starts = list(self._record.get("starts", []))
        starts.append({"started": now, "pid": os.getpid(), "from_step": fields.get("from_step", 0)})
        self._record.pop("error", None)
        self.update(
            status="running",
            pid=os.getpid(),
            host=socket.gethostname(),
            started=self._record.get("started", now),
            starts=starts,
            **fields,
        )
        self._stop.clear()
        self._thread = threading.Thread(target=self._beat, name="run-heartbeat", daemon=True)
        self._thread.start()

    def _beat(self) -> None:
        while not self._stop.wait(HEARTBEAT_S):
            with contextlib.suppress(OSError):
                self.update()

    def finish(self, state: str, **fields) -> None:
        """Stop the heartbeat and record the final ``state`` ("completed", "interrupted", "stopped", "failed")."""
        self._stop_heartbeat()
        self.update(status=state, **fields)

    def _stop_heartbeat(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
            self._thread = None

    def close(self) -> None:
        """Stop the heartbeat and release the lock (the lock file stays)."""
        self._stop_heartbeat()
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1

    # ---- checkpoints
    def latest(self) -> Path | None:
        return latest_checkpoint(self.path)

    def save(self, snapshot: Snapshot, final: bool = False, under: Path | None = None) -> Path:
        """Write ``snapshot`` as the newest checkpoint, switch the pointer, drop the older one.

        ``under``: a sub-folder of the run holding its own ``checkpoints/`` (one per group of a
        team run, :mod:`forl_ma.runs.teams`); default the run folder.

        Raises:
            CheckpointWriteError: when writing fails (disk full, read-only); the previous
                checkpoint and the pointer are untouched and no temporary file is left.
        """
        base = self.path if under is None else Path(under)
        root = base / CHECKPOINTS
        name = f"{snapshot.num_timesteps:012d}"
        previous = latest_checkpoint(base)
        target = root / name
        if previous == target:  # the same boundary again (an interrupt right after a checkpoint): same state
            write_json_atomic(root / LATEST, {"step": snapshot.num_timesteps, "dir": name, "final": bool(final)})
            return target
        try:
            path = write_checkpoint(snapshot, target)
            try:
                write_json_atomic(root / LATEST, {"step": snapshot.num_timesteps, "dir": name, "final": bool(final)})
            except BaseException:
                shutil.rmtree(path, ignore_errors=True)
                raise
        except OSError as exc:
            kept = (
                f"the last good checkpoint (step {int(previous.name)}) is kept" if previous else "no checkpoint is kept"
            )
            raise CheckpointWriteError(
                exc.errno,
                f"could not write the checkpoint of step {snapshot.num_timesteps} in "
                f"{root} ({exc.strerror or exc}); {kept}",
            ) from exc
        if previous is not None and previous != path:
            shutil.rmtree(previous, ignore_errors=True)
        return path


# ----------------------------------------------------------------------------------- callback


class CheckpointCallback(BaseCallback):
    """Snapshot the model at every rollout boundary; write a checkpoint every ``every`` steps.

    A rollout boundary (SB3's ``on_rollout_start``) is the one moment when the weights, the
    optimizer and the step counter agree and no rollout is half-collected. The last snapshot is
    kept in memory (:attr:`last`), so an interrupt can save exactly that state.

    Args:
        folder: the run folder being written.
        every: write a checkpoint when at least this many steps passed since the last one.
        metrics: the metrics callback whose ``rows`` go into each checkpoint.
        extra: JSON values stored with every snapshot (e.g. ``target_timesteps``).
        resume_from: the snapshot a resumed run started from: its RNG states are restored at
            the first boundary (after SB3's set-up, which does not draw random numbers).
        under: write the checkpoints under this sub-folder (a team run's group), without
            touching ``run.json``.
    """

    def __init__(
        self,
        folder: RunFolder,
        every: int,
        metrics,
        extra: dict | None = None,
        resume_from: Snapshot | None = None,
        under: Path | None = None,
    ):
        super().__init__()
        if every <= 0:
            raise ValueError(f"checkpoint interval must be > 0 steps, got {every}")
        self.folder = folder
        self.every = int(every)
        self.metrics = metrics
        self.extra = dict(extra or {})
        self._resume_from = resume_from
        self.under = under
        self.last: Snapshot | None = None
        self.last_written = resume_from.num_timesteps if resume_from is not None else None

    def _on_rollout_start(self) -> None:
        if self._resume_from is not None:
            restore_rng(self._resume_from)
            self._resume_from = None
        self.last = capture(self.model, {**self.extra, "metrics_rows": list(self.metrics.rows)})
        step = self.last.num_timesteps
        if self.last_written is None:
            self.last_written = step
        elif step - self.last_written >= self.every:
            if self.under is None:
                self.folder.save(self.last)
            else:
                self.folder.save(self.last, under=self.under)
            self.last_written = step
            if self.under is None:
                self.folder.update(checkpoint_step=step, timesteps=step)

    def _on_step(self) -> bool:
        return True
