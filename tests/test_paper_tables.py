"""``benchmarks/paper_tables.py --quick``: every table's pipeline (train, evaluate, probe,
aggregate over seeds, markdown + CSV + PNG) runs end to end at a toy size."""

from __future__ import annotations

import csv
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.slow
def test_paper_tables_quick(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "paper_tables.py"), "--quick", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        env=env,
        timeout=900,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    for stem in ("table1_lunarlander_v0", "table3_lunarlander_v0", "table4a_intersection_v0", "table5_highway_v0"):
        for suffix in (".md", ".csv", "_per_seed.csv", ".png"):
            assert (tmp_path / f"{stem}{suffix}").stat().st_size > 0, f"{stem}{suffix}"
    table1 = {r["row"]: r for r in csv.DictReader((tmp_path / "table1_lunarlander_v0.csv").open())}
    assert set(table1) == {"PPO", "TERL", "ExFoRL L=5"}
    assert table1["ExFoRL L=5"]["IF(2)"] and table1["PPO"]["SAP(2)"] and table1["PPO"]["WMU(5)"]
    table4a = {r["row"]: r for r in csv.DictReader((tmp_path / "table4a_intersection_v0.csv").open())}
    assert set(table4a) == {"PPO", "FoRL L=2", "AC L=2"}
    assert all(float(r["r_env@rho=0.5"]) < 0 and r["mean_waiting_time_s@rho=0.25"] for r in table4a.values())
    assert "steps/s on one core" in (tmp_path / "table5_highway_v0.md").read_text()
    assert "| PPO | 1 |" in proc.stdout
