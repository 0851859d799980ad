"""Traffic demand: fringe-to-fringe flows written as a SUMO route file.

Demand is given per *approach* (a network entry edge, i.e. an edge leaving a dead-end node)
in vehicles per hour [veh/h]. Each approach's demand is split evenly over the exit edges
of the other fringe nodes; SUMO routes each ``<flow from= to=>`` itself at insertion
(no ``duarouter`` needed). Arrivals are Bernoulli per simulated second
(``probability = veh_per_h / 3600``), so SUMO's ``--seed`` fixes the random arrivals: the
routes are fixed, the seed picks the realisation (paper, appendix A.2: "traffic demand
between 100 and 750 vehicles per hour, generated from fixed routes under a constant seed").

Accepted ``demand`` specifications (see :func:`demand_function`):

- a number: constant veh/h on every approach;
- ``"paper"``: each approach varies smoothly between 100 and 750 veh/h over a 3600 s cycle,
  approaches phase-shifted by a quarter cycle so that the busiest approach changes over the
  hour (a fixed-time plan is then never right for long);
- ``"low"`` (150 veh/h), ``"medium"`` (400), ``"high"`` (700): constant;
- a mapping ``{approach_edge_id: veh/h}`` (missing approaches get 0);
- a callable ``f(t_s, approach_index, approach_edge_id) -> veh/h``, sampled at the start of
  every ``interval_s`` block.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Callable, Mapping

import sumolib

from forl_ma.utils.io import write_text_atomic

DemandFn = Callable[[float, int, str], float]
DemandSpec = float | int | str | Mapping[str, float] | DemandFn

#: Bounds of the paper's per-approach demand [veh/h] (appendix A.2).
PAPER_MIN_VPH = 100.0
PAPER_MAX_VPH = 750.0

NAMED_CONSTANT = {"low": 150.0, "medium": 400.0, "high": 700.0}


def paper_profile(t_s: float, approach_index: int, approach_id: str = "") -> float:
    """Paper demand profile [veh/h]: ``100 + 650 * (1 + sin(2π t/3600 + k π/2)) / 2``.

    ``t_s`` simulated seconds, ``k`` the approach index. Stays within [100, 750] veh/h.
    """
    phase = 2.0 * math.pi * (t_s / 3600.0) + approach_index * math.pi / 2.0
    return PAPER_MIN_VPH + (PAPER_MAX_VPH - PAPER_MIN_VPH) * (1.0 + math.sin(phase)) / 2.0


def demand_function(demand: DemandSpec) -> DemandFn:
    """Turn a demand specification (module docstring) into ``f(t_s, k, edge_id) -> veh/h``."""
    if callable(demand):
        return demand
    if isinstance(demand, bool):
        raise TypeError(f"demand must be a number, name, mapping or callable, got {demand!r}")
    if isinstance(demand, (int, float)):
        if demand < 0:
            raise ValueError(f"demand must be >= 0 veh/h, got {demand}")
        value = float(demand)
        return lambda t, k, e: value
    if isinstance(demand, str):
        if demand == "paper":
            return paper_profile
        if demand in NAMED_CONSTANT:
            value = NAMED_CONSTANT[demand]
            return lambda t, k, e: value
        known = ", ".join(["paper", *NAMED_CONSTANT])
        raise ValueError(f"unknown demand profile {demand!r}; known profiles: {known}")
    if isinstance(demand, Mapping):
        table = {str(k): float(v) for k, v in demand.items()}
        return lambda t, k, e: table.get(e, 0.0)
    raise TypeError(f"demand must be a number, name, mapping or callable, got {type(demand).__name__}")


def fringe_edges(net: sumolib.net.Net) -> tuple[list[str], list[str]]:
    """Entry edges (leaving a dead-end node) and exit edges (entering one), sorted by id."""
    entries, exits = [], []
    for edge in net.getEdges(withInternal=False):
        if edge.getFunction() == "internal" or not edge.allows("passenger"):
            continue
        if not edge.getFromNode().getIncoming() or edge.getFromNode().getType() == "dead_end":
            entries.append(edge.getID())
        if not edge.getToNode().getOutgoing() or edge.getToNode().getType() == "dead_end":
            exits.append(edge.getID())
    return sorted(entries), sorted(exits)


def route_file_xml(
    net_file: str,
    demand: DemandSpec = "paper",
    *,
    end_s: float = 3600.0,
    interval_s: float = 300.0,
) -> tuple[ET.ElementTree, list[str]]:
    """SUMO ``<routes>`` with fringe-to-fringe ``<flow>`` elements for ``demand``.

    Args:
        net_file: the SUMO network.
        demand: veh/h per approach (see :func:`demand_function`).
        end_s: end of the demand [s]; flows are cut into ``interval_s`` blocks.
        interval_s: length of a block of constant demand [s].

    Returns:
        ``(tree, entries)``: the XML tree and the approach (entry edge) ids in the order used
        as ``approach_index``.

    Raises:
        ValueError: no fringe edges, a negative demand, or more than one vehicle per second
            per route.
    """
    fn = demand_function(demand)
    net = sumolib.net.readNet(net_file)
    entries, exits = fringe_edges(net)
    if not entries or not exits:
        raise ValueError(f"{net_file}: no fringe entry/exit edges to generate demand on")
    pairs: dict[str, list[str]] = {}
    for e in entries:
        origin = net.getEdge(e).getFromNode().getID()
        pairs[e] = [x for x in exits if net.getEdge(x).getToNode().getID() != origin]
    root = ET.Element("routes")
    ET.SubElement(root, "vType", id="car", vClass="passenger")
    n_blocks = max(1, int(math.ceil(end_s / interval_s)))
    for b in range(n_blocks):
        begin, end = b * interval_s, min((b + 1) * interval_s, end_s)
        for k, e in enumerate(entries):
            vph = float(fn(begin, k, e))
            if vph < 0:
                raise ValueError(f"demand for approach {e!r} at t={begin} s is negative ({vph})")
            dests = pairs[e]
            if vph == 0 or not dests:
                continue
            p = vph / 3600.0 / len(dests)
            if p > 1.0:
                raise ValueError(f"demand {vph} veh/h on {e!r} exceeds one vehicle per second per route")
            for x in dests:
                ET.SubElement(
                    root,
                    "flow",
                    {
                        "id": f"{e}__{x}__{b}",
                        "type": "car",
                        "from": e,
                        "to": x,
                        "begin": f"{begin:g}",
                        "end": f"{end:g}",
                        "probability": f"{p:.6f}",
                        "departLane": "best",
                        "departSpeed": "max",
                    },
                )
    return ET.ElementTree(root), entries


def write_route_file(
    net_file: str,
    out_file: str,
    demand: DemandSpec = "paper",
    *,
    end_s: float = 3600.0,
    interval_s: float = 300.0,
) -> list[str]:
    """Write :func:`route_file_xml` to ``out_file`` (atomically).

    Returns the approach (entry edge) ids in the order used as ``approach_index``.
    """
    tree, entries = route_file_xml(net_file, demand, end_s=end_s, interval_s=interval_s)
    ET.indent(tree, space="    ")
    write_text_atomic(out_file, ET.tostring(tree.getroot(), encoding="unicode") + "\n")
    return entries
