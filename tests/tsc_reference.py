"""Seeded traffic episodes reduced to comparable values, for ``tests/test_tsc_reference.py``.

:func:`record_episode` runs one episode with masked random actions and returns, per decision,
a SHA-256 of every agent's observation (float32 bytes) and the exact values of the rewards,
reward terms, lane counts, action masks and running metrics, plus the episode metrics. The
gzipped JSON files under ``tests/data/tsc_reference/`` were written by this function on the code
before the measurement speed-ups (commit 6dbd175); regenerate them only for a deliberate
change of the env's outputs::

    python -m tests.tsc_reference
"""

from __future__ import annotations

import gzip
import hashlib
import json
import os
import random

import numpy as np

DATA = os.path.join(os.path.dirname(__file__), "data")
REFERENCE_DIR = os.path.join(DATA, "tsc_reference")
NET_2X2 = os.path.join(DATA, "sumo_rl", "2x2grid", "2x2.net.xml")
ROU_2X2 = os.path.join(DATA, "sumo_rl", "2x2grid", "2x2.rou.xml")

#: name → env settings; each one exercises another measurement path
CASES: dict[str, dict] = {
    "2x2grid_defaults": dict(net_file=NET_2X2, route_file=ROU_2X2, episode_seconds=300, yellow_time=2, min_green=5),
    "2x2grid_incoming_co2": dict(
        net_file=NET_2X2, route_file=ROU_2X2, episode_seconds=120, co2="incoming", vehicle_records=False
    ),
    "2x2grid_lean": dict(net_file=NET_2X2, route_file=ROU_2X2, episode_seconds=120, co2="none", vehicle_records=False),
    "2x2grid_emissions_device": dict(
        net_file=NET_2X2, route_file=ROU_2X2, episode_seconds=120, emissions_device=True, warmup_seconds=10
    ),
}


def _plain(x):
    """JSON-ready copy: arrays → lists, numpy scalars → Python numbers (exact for float64)."""
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    return x


def _decision(obs, rewards, infos) -> dict:
    h = hashlib.sha256()
    for a in sorted(obs):
        h.update(a.encode())
        h.update(np.ascontiguousarray(obs[a], dtype=np.float32).tobytes())
    keep = ("reward_terms", "incoming_halting", "incoming_vehicles", "outgoing_vehicles", "action_mask", "metrics")
    return {
        "obs_sha256": h.hexdigest(),
        "rewards": _plain(rewards),
        "infos": {a: _plain({k: infos[a][k] for k in keep if k in infos[a]}) for a in sorted(infos)},
        "episode_metrics": _plain(next(iter(infos.values())).get("episode_metrics")),
    }


def record_episode(settings: dict, seed: int = 0) -> dict:
    """One seeded episode of ``tsc_v0(**settings)`` with masked random actions (``random.Random(seed)``)."""
    from forl_ma.envs import tsc_v0

    env = tsc_v0.parallel_env(**settings)
    try:
        obs, infos = env.reset(seed=seed)
        steps = [_decision(obs, {}, infos)]
        rng = random.Random(seed)
        while env.agents:
            acts = {}
            for a in env.agents:
                mask = infos[a].get("action_mask")
                n = env.action_space(a).n
                acts[a] = rng.choice([i for i in range(n) if mask is None or mask[i]])
            obs, rewards, _, _, infos = env.step(acts)
            steps.append(_decision(obs, rewards, infos))
        return {"steps": steps}
    finally:
        env.close()


def reference_path(name: str) -> str:
    return os.path.join(REFERENCE_DIR, f"{name}.json.gz")


def main() -> None:
    """Write the reference JSON of every case (the recording the test compares against)."""
    import libsumo

    os.makedirs(REFERENCE_DIR, exist_ok=True)
    for name, settings in CASES.items():
        rec = record_episode(settings)
        rec["sumo_version"] = libsumo.getVersion()[1]
        with gzip.open(reference_path(name), "wt") as fh:
            json.dump(rec, fh, separators=(",", ":"))
        print(name, len(rec["steps"]), "decisions")


if __name__ == "__main__":
    main()


def load_reference(name: str) -> dict:
    """The recorded episode of case ``name``."""
    with gzip.open(reference_path(name), "rt") as fh:
        return json.load(fh)
