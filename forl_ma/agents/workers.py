"""Env runners in-process or in worker processes, kept in step whatever fails.

:class:`WorkerPool` holds one :class:`~forl_ma.agents.env_runner.EnvRunner` per env copy and
sends every command to all of them before reading every reply, so an error in one worker never
leaves another's reply unread (which would make later calls return the wrong step's results).

After a failed ``step`` or ``reset`` the pool is *out of step*: the healthy copies advanced and
their results were never delivered, the failing one may be half-stepped, so every later ``step``
raises the same :class:`WorkerError` until ``reset()``. ``reset()`` first replaces each copy that
failed (or died) with a fresh one from its factory — no state of a failed env survives — then
resets all copies. (Restarting only the failed copy inside ``step`` would hide the lost step from
the caller; refusing until reset keeps every returned observation current.)

A worker that dies (a crash, ``kill -9``) is reported as a :class:`WorkerError` naming the worker
and its exit signal or code, never as a raw pipe error.
"""

from __future__ import annotations

import ast
import io
import multiprocessing as mp
import multiprocessing.connection as mp_connection
import os
import pickle
import signal
import sys
import traceback
from collections.abc import Sequence
from pathlib import Path
from types import FrameType
from typing import Any

import numpy as np

from forl_ma.agents.env_runner import EnvFactory, EnvRunner

#: Modules the fork server imports before forking workers (what every worker needs).
_PRELOAD = ("forl_ma.agents.workers",)


class WorkerError(RuntimeError):
    """An env copy failed: an exception inside it, its worker process died, or the vec env is out
    of step after an earlier failure (then ``reset()`` recovers).

    Attributes:
        worker: index of the env copy (``None`` for the out-of-step error's own origin summary).
        exitcode: the dead worker's exit code (negative: killed by signal ``-exitcode``), else None.
        remote_type: name of the exception raised in the worker, if any.
        remote_traceback: the worker's traceback text, if any.
    """

    def __init__(
        self,
        message: str,
        worker: int | None = None,
        exitcode: int | None = None,
        remote_type: str | None = None,
        remote_traceback: str | None = None,
    ):
        super().__init__(message)
        self.worker = worker
        self.exitcode = exitcode
        self.remote_type = remote_type
        self.remote_traceback = remote_traceback


def _exit_description(exitcode: int | None) -> str:
    if exitcode is None:
        return "its pipe closed (exit status unknown)"
    if exitcode < 0:
        try:
            name = signal.Signals(-exitcode).name
        except ValueError:
            name = "unknown signal"
        return f"killed by signal {-exitcode} ({name})"
    return f"exited with code {exitcode}"


def _rebuild_array(data: bytes, dtype: str, shape: tuple) -> np.ndarray:
    """A writable array of its own from :class:`_ReplyPickler`'s bytes."""
    a = np.frombuffer(bytearray(data), dtype=dtype)
    return a if len(shape) == 1 else a.reshape(shape)


class _ReplyPickler(pickle.Pickler):
    """Pickles a message on a worker's pipe (commands and replies) with plain numeric numpy
    arrays as (bytes, dtype, shape).

    NumPy's own reduction costs ~10 µs per small array; a traffic env's step reply holds several
    per light (observations, lane counts, masks), so this made up most of the serialisation time
    (grid4x4: ~0.9 ms of a 7 ms step), and each step command carries the actions as arrays too.
    The other side unpickles it with plain :func:`pickle.loads`. Other objects (and arrays of
    other dtypes or subclasses) pickle as usual.
    """

    def reducer_override(self, obj):
        if type(obj) is np.ndarray and obj.dtype.kind in "biufc" and not obj.dtype.metadata:
            return _rebuild_array, (obj.tobytes(), obj.dtype.str, obj.shape)
        return NotImplemented


def _dumps(obj: Any) -> bytes:
    buf = io.BytesIO()
    _ReplyPickler(buf, protocol=pickle.HIGHEST_PROTOCOL).dump(obj)
    return buf.getvalue()


def _reply(remote, status: str, payload: Any) -> None:
    """Send ``(status, payload)`` to the parent (read by :meth:`_RemoteHandle.recv`)."""
    remote.send_bytes(_dumps((status, payload)))


def _receive(remote) -> Any:
    """Read one message of the other side's :func:`_dumps` (either direction of the pipe)."""
    return pickle.loads(remote.recv_bytes())


def _worker(remote, parent_remote, env_fn: EnvFactory, runner_kwargs: dict) -> None:
    parent_remote.close()
    runner = None
    try:
        runner = EnvRunner(env_fn, **runner_kwargs)
        _reply(remote, "ok", None)
        while True:
            cmd, data = _receive(remote)
            if cmd == "close":
                runner.close()
                runner = None
                _reply(remote, "ok", None)
                break
            try:
                _reply(remote, "ok", getattr(runner, cmd)(*data))
            except Exception as exc:  # noqa: BLE001 - report, keep serving (the pool decides what happens next)
                _reply(remote, "error", (type(exc).__name__, str(exc), traceback.format_exc()))
    except (EOFError, KeyboardInterrupt, BrokenPipeError):
        pass
    except Exception as exc:  # noqa: BLE001 - construction failed: report it
        try:
            _reply(remote, "error", (type(exc).__name__, str(exc), traceback.format_exc()))
        except Exception:  # noqa: BLE001, S110 - the parent is gone; nothing to report to
            pass
    finally:
        if runner is not None:
            try:
                runner.close()
            except Exception:  # noqa: BLE001, S110 - best-effort cleanup while exiting
                pass
        remote.close()


class _LocalHandle:
    """An EnvRunner in this process; ``send`` runs the command, ``recv`` returns or raises."""

    def __init__(self, env_fn: EnvFactory, runner_kwargs: dict, index: int):
        self.index = index
        self.runner = EnvRunner(env_fn, **runner_kwargs)
        self._result: Any = None
        self._error: Exception | None = None

    def started(self) -> None:
        """Construction happens in ``__init__``; nothing to wait for."""

    def send(self, cmd: str, *data) -> None:
        try:
            self._result, self._error = getattr(self.runner, cmd)(*data), None
        except Exception as exc:  # noqa: BLE001 - delivered by recv, after every other copy has run
            self._result, self._error = None, exc

    def recv(self) -> Any:
        if self._error is not None:
            exc, self._error = self._error, None
            raise exc
        return self._result

    def close(self) -> None:
        self.runner.close()


class _RemoteHandle:
    """An EnvRunner in a worker process, driven over a pipe."""

    def __init__(self, env_fn: EnvFactory, runner_kwargs: dict, index: int, ctx):
        self.index = index
        self.remote, work_remote = ctx.Pipe()
        self.process = ctx.Process(target=_worker, args=(work_remote, self.remote, env_fn, runner_kwargs), daemon=True)
        self.process.start()
        work_remote.close()

    def started(self) -> None:
        """Wait for the worker's construction result (raises its WorkerError)."""
        self.recv()

    def send(self, cmd: str, *data) -> None:
        try:
            self.remote.send_bytes(_dumps((cmd, data)))
        except (BrokenPipeError, ConnectionResetError, EOFError, OSError):
            raise self._death() from None

    def recv(self) -> Any:
        try:
            status, payload = _receive(self.remote)
        except (EOFError, ConnectionResetError, BrokenPipeError, OSError):
            raise self._death() from None
        if status == "error":
            name, msg, tb = payload
            raise WorkerError(
                f"worker {self.index}: {name}: {msg}\n--- worker traceback ---\n{tb}",
                worker=self.index,
                remote_type=name,
                remote_traceback=tb,
            )
        return payload

    def _death(self) -> WorkerError:
        self.process.join(timeout=5)
        code = self.process.exitcode
        return WorkerError(
            f"worker {self.index} (pid {self.process.pid}) died: {_exit_description(code)}",
            worker=self.index,
            exitcode=code,
        )

    def close(self) -> None:
        try:
            if self.process.is_alive():
                self.remote.send_bytes(_dumps(("close", ())))
                if self.remote.poll(10):
                    self.remote.recv_bytes()
        except (EOFError, BrokenPipeError, ConnectionResetError, OSError):
            pass
        self.process.join(timeout=10)
        if self.process.is_alive():
            self.process.terminate()
            self.process.join(timeout=5)
        if self.process.is_alive():
            self.process.kill()
            self.process.join(timeout=5)
        self.remote.close()


class WorkerPool:
    """One :class:`EnvRunner` per env factory, in-process or one worker process each.

    Args:
        env_fns: zero-argument env factories (picklable for worker processes).
        runner_kwargs: ``groups`` / ``partners`` for every :class:`EnvRunner` (picklable).
        subprocess: run each copy in its own worker process.
        start_method: multiprocessing start method (default ``"forkserver"``, which keeps a
            libsumo already loaded in the parent out of the workers).
    Raises:
        RuntimeError: worker processes started from a script's top level without an
            ``if __name__ == "__main__":`` guard (see :func:`check_main_guard`).
        WorkerError: an env copy failed to build.
    """

    def __init__(
        self,
        env_fns: Sequence[EnvFactory],
        runner_kwargs: dict,
        subprocess: bool = False,
        start_method: str | None = None,
    ):
        self._fns = list(env_fns)
        self._kwargs = runner_kwargs
        self._ctx = None
        if subprocess:
            method = start_method or "forkserver"
            if method != "fork":
                check_main_guard()
            self._ctx = mp.get_context(method)
            if method == "forkserver":
                # The fork server imports these once; each worker forks from it with torch and SB3
                # loaded (1 s instead of ~30 s per worker on a loaded machine). No env module (and
                # so no libsumo) is preloaded. Takes effect when the fork server first starts.
                self._ctx.set_forkserver_preload(["__main__", *_PRELOAD])
        self.handles: list[_LocalHandle | _RemoteHandle] = []
        self._failed: set[int] = set()
        self._out_of_step: WorkerError | None = None
        self.closed = False
        try:
            self.handles = self._start(range(len(self._fns)))
        except BaseException:
            self.close()
            raise

    def __len__(self) -> int:
        return len(self.handles)

    def _start(self, indices) -> list:
        """Start the copies ``indices`` (all processes first, then wait for each)."""
        if self._ctx is None:
            return [_LocalHandle(self._fns[i], self._kwargs, i) for i in indices]
        handles: list[_RemoteHandle] = []
        try:
            for i in indices:
                handles.append(_RemoteHandle(self._fns[i], self._kwargs, i, self._ctx))
            errors = []
            for h in handles:
                try:
                    h.started()
                except WorkerError as exc:
                    errors.append(exc)
            if errors:
                raise errors[0]
        except BaseException:
            for h in handles:
                h.close()
            raise
        return handles

    def call(
        self, cmd: str, args: Sequence[tuple] | None = None, envs: Sequence[int] | None = None, advances: bool = False
    ) -> list[Any]:
        """Send ``cmd`` to the copies ``envs`` (default all), then read every reply.

        Args:
            cmd: an :class:`EnvRunner` method name.
            args: one argument tuple per copy in ``envs`` (default: no arguments).
            envs: the copies to address.
            advances: the command moves the envs (step/reset): a failure puts the pool out of step.
        Returns:
            the replies, in ``envs`` order.
        Raises:
            WorkerError: the first failing copy's error (every reply has been read first), or, for
                a ``step`` while out of step, the error that put the pool out of step.
        """
        if self.closed:
            raise WorkerError("this vec env is closed")
        if advances and cmd != "reset" and self._out_of_step is not None:
            raise WorkerError(
                f"this vec env needs reset() after an earlier failure: {self._out_of_step}",
                worker=self._out_of_step.worker,
                exitcode=self._out_of_step.exitcode,
            )
        envs = list(range(len(self.handles))) if envs is None else list(envs)
        args = [()] * len(envs) if args is None else args
        errors: dict[int, BaseException] = {}
        results: list[Any] = [None] * len(envs)
        sent: list[int] = []
        try:
            for k, e in enumerate(envs):
                try:
                    self.handles[e].send(cmd, *args[k])
                    sent.append(k)
                except WorkerError as exc:
                    errors[e] = exc
            failed_recv: dict[int, BaseException] = {}
            for k in self._arrivals(envs, sent):  # workers' replies as they come (local ones in order)
                try:
                    results[k] = self.handles[envs[k]].recv()
                except Exception as exc:  # noqa: BLE001 - collected, the first re-raised
                    failed_recv[k] = exc
            for k in sorted(failed_recv):  # (in the copies' order, whatever order they replied in)
                errors[envs[k]] = failed_recv[k]
        except BaseException as exc:  # e.g. Ctrl-C: replies may be unread; rebuild everything at reset
            self._failed.update(envs)
            if advances:
                self._out_of_step = WorkerError(f"interrupted during {cmd} ({type(exc).__name__})")
            raise
        if errors:
            self._failed.update(errors)
            first_env, first = next(iter(errors.items()))
            others = [e for e in errors if e != first_env]
            if others:
                note = f" (workers {others} failed too)"
                first.args = (f"{first.args[0] if first.args else ''}{note}", *first.args[1:])
            if advances:
                self._out_of_step = (
                    first
                    if isinstance(first, WorkerError)
                    else WorkerError(
                        f"worker {first_env}: {type(first).__name__}: {first}",
                        worker=first_env,
                        remote_type=type(first).__name__,
                    )
                )
            raise first
        if advances and cmd == "reset":
            self._out_of_step = None
        return results

    def _arrivals(self, envs: list[int], sent: list[int]):
        """The positions ``k`` of ``sent`` in the order their replies can be read: worker
        processes as each one's reply arrives (so the parent unpickles one copy's step while a
        slower copy still runs), in-process copies (already run) first."""
        remote: dict[Any, int] = {}
        for k in sent:
            h = self.handles[envs[k]]
            if isinstance(h, _RemoteHandle):
                remote[h.remote] = k
            else:
                yield k
        while remote:
            for conn in mp_connection.wait(list(remote)):
                yield remote.pop(conn)

    def reset(self, args: Sequence[tuple]) -> list[Any]:
        """Replace failed copies with fresh ones, then reset every copy (``args``: per copy)."""
        if self._failed:
            failed = sorted(self._failed)
            for e in failed:
                try:
                    self.handles[e].close()
                except Exception:  # noqa: BLE001, S110 - replaced next; a dead copy may not close
                    pass
            for e, h in zip(failed, self._start(failed)):
                self.handles[e] = h
            self._failed.clear()
        return self.call("reset", args, advances=True)

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        for h in self.handles:
            try:
                h.close()
            except Exception:  # noqa: BLE001, S110 - close the others regardless
                pass

    @property
    def processes(self) -> list:
        """The worker processes (empty for in-process copies)."""
        return [h.process for h in self.handles if isinstance(h, _RemoteHandle)]


def check_main_guard() -> None:
    """Refuse to start worker processes from a script's unguarded top-level code.

    With the ``forkserver`` and ``spawn`` start methods every worker imports the main script again
    (as ``__mp_main__``); top-level code outside ``if __name__ == "__main__":`` would then run
    again in each worker, which cannot start processes of its own and dies. This finds the main
    script's frame on the call stack and checks, from its source, that the line being executed is
    inside such a block. Interactive sessions, ``python -c`` and unreadable sources pass.

    Raises:
        RuntimeError: naming the script and line.
    """
    main = sys.modules.get("__main__")
    main_file = getattr(main, "__file__", None)
    if not main_file:
        return
    frame: FrameType | None = sys._getframe(1)
    while frame is not None:
        if frame.f_code.co_name == "<module>" and frame.f_globals.get("__name__") == "__main__":
            break
        frame = frame.f_back
    if frame is None or os.path.abspath(frame.f_code.co_filename) != os.path.abspath(main_file):
        return
    line = frame.f_lineno
    try:
        tree = ast.parse(Path(main_file).read_text())
    except (OSError, SyntaxError, ValueError, UnicodeDecodeError):
        return
    for node in ast.walk(tree):
        if (
            isinstance(node, ast.If)
            and _is_main_test(node.test)
            and node.body
            and node.body[0].lineno <= line <= (node.body[-1].end_lineno or node.body[-1].lineno)
        ):
            return
    raise RuntimeError(
        f"{main_file}, line {line}: worker processes (subprocess=True) are started from the script's "
        'top level without an `if __name__ == "__main__":` guard. Each worker imports the script again '
        'and would re-run that code; move it under `if __name__ == "__main__":` (or use subprocess=False).'
    )


def _is_main_test(test: ast.expr) -> bool:
    names = {n.id for n in ast.walk(test) if isinstance(n, ast.Name)}
    consts = {n.value for n in ast.walk(test) if isinstance(n, ast.Constant)}
    return "__name__" in names and "__main__" in consts
