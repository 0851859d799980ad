"""``forl-ma sweep SPEC``: run a sweep spec's trials locally or on Ray Tune; resumable.

    forl-ma sweep sweep.toml                        # into sweeps/<name>, as many trials as cores
    forl-ma sweep sweep.toml --out sweeps/ll --jobs 2
    forl-ma sweep sweep.toml --ray local            # Ray Tune on a Ray started here
    forl-ma sweep sweep.toml --list                 # the trials and their ids, nothing run

Run the same command again after a kill: finished trials are skipped, the others resume from
their last checkpoint. Wiring (forl_ma/cli.py): ``add_sweep_parser(subparsers)`` and
:func:`run_sweep_command`.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from forl_ma.sweeps.runner import run_sweep
from forl_ma.sweeps.spec import expand, load_sweep_spec
from forl_ma.utils.cli_args import positive_int

__all__ = ["add_sweep_parser", "run_sweep_command"]


def add_sweep_parser(subparsers, parents: list[argparse.ArgumentParser] = ()) -> argparse.ArgumentParser:
    """Add the ``sweep`` sub-command to an ``argparse`` sub-parsers object; returns it."""
    p = subparsers.add_parser(
        "sweep",
        parents=list(parents),
        help="run a sweep spec (grid or random search) as resumable trials, locally or on Ray Tune",
        description=__doc__.split("\n\n")[0],
    )
    p.add_argument("spec", help="sweep spec (.toml, or .json); see forl_ma.sweeps.spec for the format")
    p.add_argument(
        "--out", default=None, help="sweep folder (default sweeps/<spec name>); an existing one is continued"
    )
    p.add_argument("--jobs", type=positive_int, default=None, help="local engine: CPUs to fill (default: all cores)")
    p.add_argument(
        "--ray",
        default=None,
        metavar="local|auto|ADDRESS",
        help="run the trials on Ray Tune: a Ray started here, the running cluster, or its address "
        '(needs pip install "forl-ma[ray]")',
    )
    p.add_argument("--list", action="store_true", help="print the trials and their ids; run nothing")
    return p


def run_sweep_command(a: argparse.Namespace) -> int:
    """Run ``forl-ma sweep``; exit status 1 when a trial failed."""
    spec = load_sweep_spec(a.spec)
    if a.list:
        for trial in expand(spec):
            print(f"{trial.id}  {trial.label}")
        return 0
    out = Path(a.out) if a.out else Path("sweeps") / spec.name
    outcome = run_sweep(spec, out, jobs=a.jobs, ray=a.ray)
    return 1 if outcome["failed"] else 0
