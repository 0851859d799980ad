"""The SUMO input files an env generates, in one temporary folder: :class:`ScenarioFiles`.

Generated files are SUMO XML built with :mod:`xml.etree.ElementTree` and written atomically
(:func:`forl_ma.utils.io.write_text_atomic`): the route file of a ``demand=`` env
(:func:`forl_ma.envs.tsc.demand.route_file_xml`) and the actuated programs of the lights that
``sumo_programs`` hands to SUMO's actuated control. :meth:`ScenarioFiles.ensure` re-creates
them when :meth:`ScenarioFiles.cleanup` (the env's ``close``) removed them, so an env can be
reset after ``close``.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Mapping

from forl_ma.envs.tsc.config import TrafficConfig
from forl_ma.envs.tsc.demand import route_file_xml
from forl_ma.envs.tsc.measurements import WAITING_MEANDATA_ID
from forl_ma.envs.tsc.network import NetworkError
from forl_ma.envs.tsc.traffic_signal import TrafficSignal
from forl_ma.utils.io import write_text_atomic

__all__ = ["ACTUATED_PROGRAM_ID", "ScenarioFiles", "actuated_programs_xml"]

#: SUMO programID of the actuated programs built for ``sumo_programs={tls: "actuated"}``.
ACTUATED_PROGRAM_ID = "forl_actuated"


def actuated_programs_xml(signals: Mapping[str, TrafficSignal], lights: list[str]) -> ET.ElementTree:
    """A SUMO ``<additional>`` with an actuated ``<tlLogic>`` for each of ``lights``.

    Each is the light's own program with its greens made actuated (gap-based): ``minDur`` =
    min(5 s, duration), ``maxDur`` = max(2 × duration, 10 s); other phases keep their duration.
    """
    root = ET.Element("additional")
    for tid in lights:
        sig = signals[tid]
        logic = ET.SubElement(root, "tlLogic", id=tid, programID=ACTUATED_PROGRAM_ID, type="actuated", offset="0")
        for ph in sig.fixed_program:
            attrs = {"duration": f"{ph.duration:g}"}
            if ph.state in sig.green_phases:
                attrs["minDur"] = f"{min(5.0, ph.duration):g}"
                attrs["maxDur"] = f"{max(2.0 * ph.duration, 10.0):g}"
            attrs["state"] = ph.state
            ET.SubElement(logic, "phase", attrs)
    return ET.ElementTree(root)


def waiting_meandata_xml(signals: Mapping[str, TrafficSignal], output: str) -> ET.ElementTree:
    """A SUMO ``<additional>`` with one ``laneData`` over the edges of the lights' incoming lanes
    (``waiting="meandata"``, :mod:`~forl_ma.envs.tsc.measurements`): a single interval as long
    as any simulation, whose running totals the env reads; written to ``output`` at the end."""
    edges = dict.fromkeys(ln.rsplit("_", 1)[0] for s in signals.values() for ln in s.incoming_lanes)
    root = ET.Element("additional")
    ET.SubElement(
        root,
        "laneData",
        id=WAITING_MEANDATA_ID,
        file=output,
        period=str(10**9),
        edges=" ".join(edges),
        excludeEmpty="false",
    )
    return ET.ElementTree(root)


def _write_xml(path: str, tree: ET.ElementTree) -> str:
    ET.indent(tree, space="    ")
    write_text_atomic(path, ET.tostring(tree.getroot(), encoding="unicode") + "\n")
    return path


class ScenarioFiles:
    """Paths of the SUMO inputs of one env; generated ones live in a private temporary folder.

    Args:
        config: the env's :class:`~forl_ma.envs.tsc.config.TrafficConfig`.
        signals: the env's lights (for the actuated programs).

    Raises:
        NetworkError: a given route or additional file does not exist.
    """

    def __init__(self, config: TrafficConfig, signals: Mapping[str, TrafficSignal]) -> None:
        self.config = config
        self.signals = signals
        self._tmpdir: str | None = None
        if config.route_file is not None and not os.path.isfile(config.route_file):
            raise NetworkError(f"route file not found: {config.route_file!r}")
        for f in config.additional_files:
            if not os.path.isfile(f):
                raise NetworkError(f"additional file not found: {f!r}")
        self._actuated = [t for t, p in config.sumo_programs.items() if p == "actuated"]
        self.ensure()

    @property
    def workdir(self) -> str:
        """The private temporary folder (created on first use)."""
        if self._tmpdir is None or not os.path.isdir(self._tmpdir):
            self._tmpdir = tempfile.mkdtemp(prefix="forl_tsc_")
        return self._tmpdir

    @property
    def route_file(self) -> str:
        """The route file SUMO reads (the given one, or the generated demand)."""
        if self.config.route_file is not None:
            return self.config.route_file
        return os.path.join(self.workdir, "demand.rou.xml")

    @property
    def additional_files(self) -> list[str]:
        """The ``-a`` files: the user's, then the generated actuated programs (if any)."""
        out = list(self.config.additional_files)
        if self._actuated:
            out.append(os.path.join(self.workdir, "actuated.add.xml"))
        if self.config.waiting == "meandata":
            out.append(self.waiting_meandata)
        return out

    @property
    def waiting_meandata(self) -> str:
        """The ``laneData`` definition of ``waiting="meandata"`` (its output lands beside it)."""
        return os.path.join(self.workdir, "waiting.add.xml")

    @property
    def tripinfo(self) -> str:
        """Where SUMO writes the tripinfo output (emissions device only; one file, overwritten)."""
        return os.path.join(self.workdir, "tripinfo.xml")

    def ensure(self) -> None:
        """Write every generated file that is missing."""
        cfg = self.config
        if cfg.demand is not None and not os.path.isfile(self.route_file):
            end_s = float(cfg.begin_seconds + cfg.warmup_seconds + cfg.episode_seconds)
            _write_xml(self.route_file, route_file_xml(cfg.net_file, cfg.demand, end_s=end_s)[0])
        if self._actuated:
            path = os.path.join(self.workdir, "actuated.add.xml")
            if not os.path.isfile(path):
                _write_xml(path, actuated_programs_xml(self.signals, self._actuated))
        if cfg.waiting == "meandata" and not os.path.isfile(self.waiting_meandata):
            _write_xml(
                self.waiting_meandata, waiting_meandata_xml(self.signals, os.path.join(self.workdir, "waiting.xml"))
            )

    def cleanup(self) -> None:
        """Delete the temporary folder and everything in it. Idempotent."""
        if self._tmpdir is not None:
            shutil.rmtree(self._tmpdir, ignore_errors=True)
            self._tmpdir = None
