"""The env's outputs equal a recording made before the measurement speed-ups.

Seeded 2x2grid episodes (sumo-rl's network) with masked random actions, in the four
measurement modes (defaults: network CO2 + trip records; CO2 of the incoming lanes only; no
CO2 and no records; SUMO's emissions device): every observation bit for bit, every reward,
reward term (its CO2 term included), lane count, mask and running / episode metric exactly
(:mod:`tests.tsc_reference`). Only the *network* CO2 (``network_co2_kg``, the episode's
``total_co2_kg``) may differ in the last bits: it is summed per vehicle now, per edge before
(the same vehicles' emissions added in another order).
"""

import json
import os

import libsumo
import pytest

from tests.tsc_reference import CASES, DATA, NET_2X2, ROU_2X2, load_reference, record_episode

#: network CO2 totals: summed in another order than at recording time (module docstring)
REORDERED_SUMS = ("network_co2_kg", "total_co2_kg")
#: metrics added after the recording (the insertion backlog, tests/test_tsc_insertion.py): not compared
ADDED_AFTER_RECORDING = ("insertion_backlog", "max_insertion_backlog")


def split_reordered(x, out: list):
    """``x`` without the :data:`REORDERED_SUMS` entries, which are appended to ``out``."""
    if isinstance(x, dict):
        kept = {}
        for k, v in x.items():
            if k in ADDED_AFTER_RECORDING:
                continue
            if k in REORDERED_SUMS:
                out.append(v)
            else:
                kept[k] = split_reordered(v, out)
        return kept
    if isinstance(x, list):
        return [split_reordered(v, out) for v in x]
    return x


@pytest.mark.parametrize("name", sorted(CASES))
def test_seeded_episode_equals_recording(name):
    ref = load_reference(name)
    if ref["sumo_version"] != libsumo.getVersion()[1]:
        pytest.skip(f"recorded with {ref['sumo_version']}, running {libsumo.getVersion()[1]}")
    got = record_episode(CASES[name])["steps"]
    assert len(got) == len(ref["steps"])
    for t, (g, r) in enumerate(zip(got, ref["steps"])):
        for key in ("obs_sha256", "rewards", "infos", "episode_metrics"):
            g_sums, r_sums = [], []
            g_rest, r_rest = split_reordered(g[key], g_sums), split_reordered(r[key], r_sums)
            # as JSON text: floats exactly (shortest repr), NaN equal to NaN
            assert json.dumps(g_rest, sort_keys=True) == json.dumps(r_rest, sort_keys=True), f"decision {t}: {key}"
            assert g_sums == pytest.approx(r_sums, rel=1e-12, nan_ok=True), f"decision {t}: {key} network CO2"


SINGLE = os.path.join(DATA, "sumo_rl", "single-intersection", "single-intersection")


@pytest.mark.parametrize(
    "net, route",
    [(NET_2X2, ROU_2X2), (SINGLE + ".net.xml", SINGLE + ".rou.xml")],
    ids=["2x2grid: summed per vehicle", "single-intersection: summed per edge"],
)
def test_network_co2_equals_sum_over_edges_with_teleports(net, route):
    """The network CO2 (summed per vehicle or per edge, whichever is cheaper) equals SUMO's
    per-edge totals, also while vehicles teleport."""
    from forl_ma.envs import tsc_v0

    env = tsc_v0.parallel_env(net_file=net, route_file=route, episode_seconds=240, time_to_teleport=5)
    edge_total = [0.0]

    def per_edge(e):
        edge_total[0] += sum(map(e.conn.edge.getCO2Emission, e.conn.edge.getIDList()))

    env.add_step_listener(per_edge)
    try:
        env.reset(seed=0)
        while env.agents:  # the lights never change: the other approaches jam and teleport
            _, _, _, _, infos = env.step({a: 0 for a in env.agents})
        metrics = infos[env.possible_agents[0]]["metrics"]
        assert metrics["teleports"] > 0
        assert metrics["network_co2_kg"] == pytest.approx(edge_total[0] / 1e6, rel=1e-12)
    finally:
        env.close()
