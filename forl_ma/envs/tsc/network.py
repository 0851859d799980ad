"""Read a SUMO network file and build one :class:`TrafficSignal` per traffic light."""

from __future__ import annotations

import os
import xml.sax
from collections.abc import Sequence

import sumolib

from forl_ma.envs.tsc.traffic_signal import Link, ProgramPhase, TrafficSignal


class NetworkError(ValueError):
    """The network file is missing, malformed, or has no usable traffic light."""


def read_net(net_file: str) -> sumolib.net.Net:
    """Parse ``net_file`` with sumolib (programs included); clear errors for bad files."""
    if not isinstance(net_file, (str, os.PathLike)):
        raise NetworkError(f"net_file must be a path, got {type(net_file).__name__}")
    net_file = os.fspath(net_file)
    if not os.path.isfile(net_file):
        raise NetworkError(f"network file not found: {net_file!r}")
    try:
        net = sumolib.net.readNet(net_file, withPrograms=True)
    except (xml.sax.SAXException, Exception) as exc:
        raise NetworkError(f"malformed SUMO network file {net_file!r}: {exc}") from exc
    if not net.getEdges():
        raise NetworkError(f"{net_file!r} contains no edges: is it a SUMO .net.xml file?")
    return net


def build_signals(
    net: sumolib.net.Net,
    net_file: str,
    *,
    tls_ids: Sequence[str] | None = None,
    **signal_kwargs,
) -> dict[str, TrafficSignal]:
    """One :class:`TrafficSignal` per traffic light (or per id in ``tls_ids``), sorted by id.

    Lights without controlled links or without a green phase are skipped; if none remains
    :class:`NetworkError` is raised.
    """
    lights = {t.getID(): t for t in net.getTrafficLights()}
    if not lights:
        raise NetworkError(f"{net_file!r} has no traffic lights: nothing to control")
    if tls_ids is not None:
        missing = [t for t in tls_ids if t not in lights]
        if missing:
            raise NetworkError(f"traffic lights {missing} not in {net_file!r}; it has {sorted(lights)}")
        chosen = list(tls_ids)
    else:
        chosen = sorted(lights)
    signals: dict[str, TrafficSignal] = {}
    for tid in chosen:
        tls = lights[tid]
        programs = tls.getPrograms()
        if not programs or not tls.getConnections():
            continue
        pid = "0" if "0" in programs else sorted(programs)[0]
        phases = [
            ProgramPhase(p.state, float(p.duration), float(p.minDur), float(p.maxDur))
            for p in programs[pid].getPhases()
        ]
        links = [Link(int(idx), ln_in.getID(), ln_out.getID()) for ln_in, ln_out, idx in tls.getConnections()]
        lengths = {ln_in.getID(): float(ln_in.getLength()) for ln_in, _, _ in tls.getConnections()}
        try:
            offset = float(programs[pid].getOffset() or 0)
            signals[tid] = TrafficSignal(
                tid, phases, links, lengths, program_id=pid, program_offset=offset, **signal_kwargs
            )
        except ValueError as exc:
            if "no green phase" in str(exc) and tls_ids is None:
                continue
            raise
    if not signals:
        raise NetworkError(f"{net_file!r}: no traffic light with controlled links and a green phase")
    return signals
