"""File output that never leaves a half-written file: write to a temp file, fsync, rename.

Every writer here creates a temporary file in the target's folder (so the final
``os.replace`` is an atomic rename on the same file system), writes and fsyncs it, gives it the
usual file mode (``0o666`` minus the umask; ``mkstemp`` creates ``0o600``) and moves it over
the target. On any error — a full disk, a signal, a serialisation error — the temp file is
removed and the target is left as it was. A reader therefore sees either the old file or the
complete new one.

JSON output goes through :func:`json_default`, the one place that says how numpy scalars,
arrays and paths become JSON.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import tempfile
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import IO, Any

import numpy as np

__all__ = [
    "atomic_writer",
    "json_default",
    "write_bytes_atomic",
    "write_csv_atomic",
    "write_figure_atomic",
    "write_json_atomic",
    "write_text_atomic",
]


def atomic_writer(path: str | os.PathLike, write: Callable[[IO[bytes]], Any]) -> Path:
    """Call ``write(fh)`` on a binary temp file next to ``path``, then move it onto ``path``.

    Args:
        path: the target file; its folder is created if missing.
        write: writes the whole content to the open binary file handle it is given
            (e.g. ``lambda fh: np.savez_compressed(fh, **arrays)``).
    Returns:
        ``path`` as a :class:`~pathlib.Path`.
    Raises:
        OSError: when the folder cannot be created or the disk is full or read-only; the temp
            file is removed and ``path`` is unchanged. Any error raised by ``write`` is
            re-raised the same way.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return path


def write_bytes_atomic(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (see :func:`atomic_writer`)."""
    return atomic_writer(path, lambda fh: fh.write(data))


def write_text_atomic(path: str | os.PathLike, text: str, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` atomically (see :func:`atomic_writer`)."""
    return write_bytes_atomic(path, text.encode(encoding))


def json_default(obj: Any) -> Any:
    """``default=`` hook for :func:`json.dumps`: numpy scalars and arrays, paths, sets.

    Args:
        obj: a value the json module cannot serialise by itself.
    Returns:
        a plain Python value (``np.float32(1.5)`` → ``1.5``, arrays → nested lists,
        ``Path`` → ``str``, sets → sorted lists).
    Raises:
        TypeError: for any other type, naming it.
    """
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    if isinstance(obj, (set, frozenset)):
        return sorted(obj)
    raise TypeError(f"{type(obj).__name__} is not JSON serialisable")


def to_json_text(data: Any, nan_as_null: bool = False, indent: int | None = 2) -> str:
    """Serialise ``data`` with :func:`json_default`; a trailing newline is added.

    Args:
        data: any JSON-like value, numpy values included.
        nan_as_null: write NaN as ``null`` (strict JSON has no NaN) instead of ``NaN``.
        indent: as for :func:`json.dumps`.
    """
    if nan_as_null:
        data = _nan_to_none(data)
    return json.dumps(data, indent=indent, default=json_default) + "\n"


def write_json_atomic(path: str | os.PathLike, data: Any, nan_as_null: bool = False) -> Path:
    """Write ``data`` as indented JSON to ``path`` atomically (numpy values via :func:`json_default`).

    Args:
        path: target file.
        data: the value to write.
        nan_as_null: write NaN as ``null`` (see :func:`to_json_text`).
    """
    return write_text_atomic(path, to_json_text(data, nan_as_null=nan_as_null))


def write_csv_atomic(path: str | os.PathLike, rows: Iterable[Mapping[str, Any]]) -> Path:
    """Write dict rows as CSV atomically; the header is the union of keys in first-seen order."""
    rows = list(rows)
    fields: list[str] = []
    for row in rows:
        fields.extend(k for k in row if k not in fields)
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=fields)
    writer.writeheader()
    writer.writerows(rows)
    return write_text_atomic(path, buf.getvalue())


def write_figure_atomic(fig: Any, path: str | os.PathLike, **savefig_kwargs: Any) -> Path:
    """``fig.savefig`` (a matplotlib figure) to ``path`` atomically.

    The format is taken from ``path``'s suffix (the temp file's ``.tmp`` suffix would
    otherwise confuse matplotlib) unless ``format=`` is given.
    """
    path = Path(path)
    fmt = savefig_kwargs.pop("format", None) or path.suffix.lstrip(".") or "png"
    return atomic_writer(path, lambda fh: fig.savefig(fh, format=fmt, **savefig_kwargs))


def _nan_to_none(obj: Any) -> Any:
    """``obj`` with every NaN (Python or numpy, also inside arrays) replaced by ``None``."""
    if isinstance(obj, (np.generic, np.ndarray)):
        obj = obj.tolist()
    if isinstance(obj, float):
        return None if math.isnan(obj) else obj
    if isinstance(obj, Mapping):
        return {(k.item() if isinstance(k, np.generic) else k): _nan_to_none(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_nan_to_none(v) for v in obj]
    return obj


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
