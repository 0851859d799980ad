"""Generate the SUMO networks and default route files shipped in ``forl_ma/envs/data/``.

Run once (output is committed):  ``python scripts/generate_networks.py``

Uses ``netgenerate`` from the ``eclipse-sumo`` package. Every signalised junction is a
four-arm junction with two through lanes plus a dedicated 100 m left-turn lane per approach
(``--turn-lanes 1``), so its own static program has 4 green phases (N-S through with
permissive left, N-S protected left, E-W through, E-W protected left), 3 s yellow each.

- ``intersection``: one junction (tls id ``A0``), 300 m arms.
- ``arterial``: a corridor of 3 junctions ``A0, B0, C0`` 300 m apart, 300 m side arms.
- ``grid``: 2x2 junctions ``A0, A1, B0, B1`` 300 m apart, 300 m outer arms.

Default routes: the ``"paper"`` demand profile (100-750 veh/h per approach, see
``forl_ma/envs/tsc/demand.py``) for 3600 s.
"""

from __future__ import annotations

import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, ROOT)

from forl_ma.envs.tsc.demand import write_route_file  # noqa: E402

DATA = os.path.join(ROOT, "forl_ma", "envs", "data")

COMMON = [
    "--grid",
    "--grid.length",
    "300",
    "--grid.attach-length",
    "300",
    "--default.lanenumber",
    "2",
    "--default.speed",
    "13.89",
    "--turn-lanes",
    "1",
    "--turn-lanes.length",
    "100",
    "--default-junction-type",
    "traffic_light",
    "--tls.layout",
    "opposites",
    "--tls.yellow.time",
    "3",
    "--tls.left-green.time",
    "12",
    "--no-turnarounds",
    "true",
    "--seed",
    "0",
    "--no-warnings",
    "true",
]

NETWORKS = {
    "intersection": ["--grid.x-number", "1", "--grid.y-number", "1"],
    "arterial": ["--grid.x-number", "3", "--grid.y-number", "1"],
    "grid": ["--grid.x-number", "2", "--grid.y-number", "2"],
}


def main() -> None:
    from sumo import SUMO_HOME

    netgenerate = os.path.join(SUMO_HOME, "bin", "netgenerate")
    for name, extra in NETWORKS.items():
        out_dir = os.path.join(DATA, name)
        os.makedirs(out_dir, exist_ok=True)
        net = os.path.join(out_dir, f"{name}.net.xml")
        subprocess.run([netgenerate, *COMMON, *extra, "-o", net], check=True)
        rou = os.path.join(out_dir, f"{name}.rou.xml")
        entries = write_route_file(net, rou, "paper", end_s=3600.0)
        print(f"{name}: {net} ({len(entries)} approaches) + {rou}")


if __name__ == "__main__":
    main()
