"""The README's main job: ``forl-ma demo`` on the shipped checkpoints, and with ``--train``."""

from __future__ import annotations

import csv
import json

import pytest

from forl_ma.cli import main as cli_main
from forl_ma.experiments.demo import CHECKPOINTS, ROWS
from forl_ma.experiments.glosa_table import row_spec

DEMO_ROWS = list(ROWS)


def _check_outputs(out, capsys) -> dict:
    printed = capsys.readouterr().out
    for label in ("fixed-time + GLOSA (ours)", "PPO + GLOSA", "FoRL L=5 + GLOSA + FT"):
        assert label in printed
    table = list(csv.DictReader(open(out / "table.csv")))
    assert [r["row"] for r in table] == DEMO_ROWS
    by = {r["row"]: r for r in table}
    assert by["fixed"]["IF_L"] == "nan" and 0.0 <= float(by["forl5"]["IF_L"]) <= 1.0
    for r in table:
        assert float(r["mean_waiting_time_s"]) >= 0 and float(r["total_co2_kg"]) > 0
    assert (out / "time_space.png").stat().st_size > 1000
    summary = json.loads((out / "summary.json").read_text())
    assert not list(out.glob("*.tmp*"))  # written then renamed
    return summary


def test_shipped_checkpoints_record_their_commands():
    for name in ("ppo", "forl5", "forl5_glosa_ft"):
        run = json.loads((CHECKPOINTS / name / "run.json").read_text())
        assert run["status"] == "completed"
        assert run["command"][1] in ("train", "finetune") and run["command"][0].endswith("forl-ma")
    assert (CHECKPOINTS / "COMMANDS.sh").exists()
    config = json.loads((CHECKPOINTS / "forl5_glosa_ft" / "config.json").read_text())
    assert config["init_from"].endswith("forl5") and config["env"]["glosa"]["penetration"] == 1.0


def test_demo_on_shipped_checkpoints(tmp_path, capsys):
    out = tmp_path / "demo"
    assert cli_main(["demo", "--episodes", "1", "--out", str(out)]) == 0
    summary = _check_outputs(out, capsys)
    assert summary["checkpoints"] == str(CHECKPOINTS)
    assert summary["runs"]["forl5"]["command"][1] == "train"


@pytest.mark.slow
def test_demo_trains_its_own_agents(tmp_path, capsys):
    out = tmp_path / "demo"
    assert (
        cli_main(["demo", "--train", "--timesteps", "64", "--ft-timesteps", "64", "--episodes", "1", "--out", str(out)])
        == 0
    )
    summary = _check_outputs(out, capsys)
    assert summary["checkpoints"] == str(out / "runs")
    ft = json.loads((out / "runs" / "forl5_glosa_ft" / "config.json").read_text())
    assert ft["init_from"] == str(out / "runs" / "forl5") and ft["env"]["glosa"] is not None


def test_demo_names_missing_checkpoints(tmp_path, capsys):
    with pytest.raises(SystemExit, match="no checkpoint .*forl5.*--train"):
        cli_main(["demo", "--checkpoints", str(tmp_path), "--out", str(tmp_path / "out")])


def test_row_specs():
    assert row_spec("fixed") == (None, False, False)
    assert row_spec("fixed_sumo_glosa") == (None, False, False)  # SUMO's device, not ours
    assert row_spec("forl10_glosa_ft_conf") == ("forl10", True, True)
    assert row_spec("plan5_glosa") == ("plan5", True, False)
    with pytest.raises(ValueError, match="unknown row 'ppo_ft'"):
        row_spec("ppo_ft")
