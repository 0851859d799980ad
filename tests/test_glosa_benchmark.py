"""benchmarks/glosa.py end to end on the rows that need no training (tiny budgets): table,
CSV/JSON and the time-space plot are written; the summary and checks are computed."""

from __future__ import annotations

import csv
import importlib.util
import json
import math
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def load_benchmark():
    spec = importlib.util.spec_from_file_location("glosa_benchmark", ROOT / "benchmarks" / "glosa.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_fixed_time_rows_end_to_end(tmp_path):
    bench = load_benchmark()
    out = tmp_path / "glosa"
    rc = bench.main(
        [
            "--rows",
            "fixed,fixed_glosa,fixed_sumo_glosa",
            "--eval-episodes",
            "1",
            "--episode-seconds",
            "150",
            "--plot-window",
            "0,150",
            "--out",
            str(out),
        ]
    )
    assert rc == 0
    table = list(csv.DictReader(open(out / "table.csv")))
    assert [r["row"] for r in table] == ["fixed", "fixed_glosa", "fixed_sumo_glosa"]
    res = json.loads((out / "results.json").read_text())
    assert res["budgets"]["episode_seconds"] == 150
    assert (out / "time_space_fixed.png").stat().st_size > 1000
    by = {r["row"]: r for r in res["table"]}
    assert all(math.isnan(r["IF_L"]) for r in res["table"])  # no forecasts on these rows
    # our GLOSA and SUMO's change the episode; no GLOSA does not advise anybody
    assert by["fixed_glosa"]["stops_per_vehicle"] != by["fixed"]["stops_per_vehicle"]
    assert by["fixed_sumo_glosa"]["stops_per_vehicle"] != by["fixed"]["stops_per_vehicle"]
    assert "fixed_glosa_fewer_stops" in res["checks"] and "fixed_glosa_vs_sumo_waiting_rel" in res["checks"]
    eps = [e for e in res["episodes"] if e["row"] == "fixed_glosa"]
    assert eps[0]["glosa_advised_vehicle_s"] > 0 and eps[0]["equipped_vehicles"] == eps[0]["vehicles"]


def test_checks_and_summary_on_known_numbers():
    bench = load_benchmark()
    eps = [
        {
            "row": "fixed",
            "mean_waiting_time_s": 10.0,
            "total_co2_kg": 5.0,
            "IF_L": float("nan"),
            "stops_per_vehicle": 0.6,
            "mean_travel_time_s": 60.0,
        },
        {
            "row": "fixed",
            "mean_waiting_time_s": 12.0,
            "total_co2_kg": 7.0,
            "IF_L": float("nan"),
            "stops_per_vehicle": 0.4,
            "mean_travel_time_s": 62.0,
        },
        {
            "row": "fixed_glosa",
            "mean_waiting_time_s": 6.0,
            "total_co2_kg": 5.5,
            "IF_L": float("nan"),
            "stops_per_vehicle": 0.3,
            "mean_travel_time_s": 63.0,
        },
        {
            "row": "fixed_sumo_glosa",
            "mean_waiting_time_s": 5.0,
            "total_co2_kg": 6.0,
            "IF_L": float("nan"),
            "stops_per_vehicle": 0.2,
            "mean_travel_time_s": 61.0,
        },
    ]
    table = bench.summarise(eps, ["fixed", "fixed_glosa", "fixed_sumo_glosa"])
    assert table[0]["mean_waiting_time_s"] == 11.0 and table[0]["mean_waiting_time_s_std"] == 1.0
    c = bench.checks(table)
    assert c["fixed_glosa_fewer_stops"] and c["fixed_glosa_less_co2"]
    assert math.isclose(c["fixed_glosa_vs_sumo_waiting_rel"], 0.2)
    assert c["fixed_glosa_within_10pct_of_sumo_or_better"] is False
