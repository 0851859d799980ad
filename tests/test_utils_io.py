"""forl_ma.utils.io: atomic writes leave the old file or the complete new one, never a temp file."""

from __future__ import annotations

import errno
import json
import os
import stat
from pathlib import Path

import numpy as np
import pytest

from forl_ma.utils import io as fio


def test_json_with_numpy_values_round_trips(tmp_path):
    path = fio.write_json_atomic(
        tmp_path / "sub" / "a.json",
        {
            "i": np.int64(3),
            "f": np.float32(1.5),
            "arr": np.arange(3),
            "p": Path("x/y"),
            "s": {2, 1},
        },
    )
    assert json.loads(path.read_text()) == {"i": 3, "f": 1.5, "arr": [0, 1, 2], "p": "x/y", "s": [1, 2]}
    assert os.listdir(tmp_path / "sub") == ["a.json"]


def test_nan_as_null_writes_strict_json(tmp_path):
    path = fio.write_json_atomic(
        tmp_path / "r.json",
        {"a": float("nan"), "b": [np.float64("nan"), 1.0], "c": {np.int64(2): np.array([np.nan])}},
        nan_as_null=True,
    )
    assert json.loads(path.read_text()) == {"a": None, "b": [None, 1.0], "c": {"2": [None]}}
    assert "NaN" not in path.read_text()


def test_json_default_rejects_unknown_types_by_name():
    with pytest.raises(TypeError, match="object is not JSON serialisable"):
        fio.json_default(object())


def test_file_mode_follows_umask(tmp_path):
    path = fio.write_text_atomic(tmp_path / "t.txt", "hi")
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~umask


def test_csv_header_is_union_of_keys(tmp_path):
    path = fio.write_csv_atomic(tmp_path / "t.csv", [{"a": 1}, {"b": 2, "a": 3}])
    assert path.read_text().splitlines() == ["a,b", "1,", "3,2"]


@pytest.mark.parametrize("fail_at", ["write", "fsync", "replace"])
def test_failure_keeps_old_file_and_removes_temp(tmp_path, monkeypatch, fail_at):
    target = tmp_path / "data.json"
    target.write_text("old")
    disk_full = OSError(errno.ENOSPC, "No space left on device")

    def failing(*args, **kwargs):
        raise disk_full

    if fail_at == "fsync":
        monkeypatch.setattr(fio.os, "fsync", failing)
    elif fail_at == "replace":
        monkeypatch.setattr(fio.os, "replace", failing)

    def write(fh):
        fh.write(b"partial")
        if fail_at == "write":
            raise disk_full

    with pytest.raises(OSError) as exc:
        fio.atomic_writer(target, write)
    assert exc.value.errno == errno.ENOSPC
    assert target.read_text() == "old"
    assert os.listdir(tmp_path) == ["data.json"]


def test_unserialisable_json_leaves_no_file(tmp_path):
    with pytest.raises(TypeError):
        fio.write_json_atomic(tmp_path / "x.json", {"a": object()})
    assert os.listdir(tmp_path) == []


def test_figure_is_written_in_the_suffix_format(tmp_path):
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    ax.plot([0, 1])
    try:
        png = fio.write_figure_atomic(fig, tmp_path / "f.png", dpi=50)
        svg = fio.write_figure_atomic(fig, tmp_path / "f.svg")
    finally:
        plt.close(fig)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert b"<svg" in svg.read_bytes()[:500]
    assert sorted(os.listdir(tmp_path)) == ["f.png", "f.svg"]
