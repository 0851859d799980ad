"""The env's outputs equal a recording made before the measurement speed-ups.

Seeded 2x2grid episodes (sumo-rl's network) with masked random actions, in the four
measurement modes (defaults: network CO2 + trip records; CO2 of the incoming lanes only; no
CO2 and no records; SUMO's emissions device): every observation bit for bit, every reward,
reward term, lane count, mask and running / episode metric exactly (:mod:`tests.tsc_reference`).
"""

import json

import libsumo
import pytest

from tests.tsc_reference import CASES, load_reference, record_episode


@pytest.mark.parametrize("name", sorted(CASES))
def test_seeded_episode_equals_recording(name):
    ref = load_reference(name)
    if ref["sumo_version"] != libsumo.getVersion()[1]:
        pytest.skip(f"recorded with {ref['sumo_version']}, running {libsumo.getVersion()[1]}")
    got = record_episode(CASES[name])["steps"]
    assert len(got) == len(ref["steps"])
    for t, (g, r) in enumerate(zip(got, ref["steps"])):
        for key in ("obs_sha256", "rewards", "infos", "episode_metrics"):
            # as JSON text: floats exactly (shortest repr), NaN equal to NaN
            assert json.dumps(g[key], sort_keys=True) == json.dumps(r[key], sort_keys=True), (
                f"decision {t}: {key} differs"
            )
