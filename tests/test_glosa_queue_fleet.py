"""The fleet's own choices of the queue-aware variant in real SUMO (libsumo, a 300 s
intersection_v0 episode with SUMO's static program): no advice near insertion, hysteresis
between commands, the raised speed factor handed back after the light, and the variant
removing stops that the paper's Algorithm 1 adds."""

from __future__ import annotations

import pytest

from forl_ma.envs import intersection_v0
from forl_ma.glosa import GlosaConfig, attach_glosa
from forl_ma.glosa.config import ADVISORY_VARIANTS

SECONDS = 300


def run(config: GlosaConfig, listener=None):
    env = intersection_v0.parallel_env(seed=0, episode_seconds=SECONDS, sumo_programs={"A0": "static"})
    try:
        system = attach_glosa(env, config)
        if listener is not None:
            env.add_step_listener(listener(system))
        _, infos = env.reset()
        while env.agents:
            _, _, _, _, infos = env.step({"A0": infos["A0"]["green_phase"]})
        return env.episode_metrics, system
    finally:
        env.close()


class Audit:
    """After the fleet each second: who is commanded where, and speed factors."""

    def __init__(self, system):
        self.system = system
        self.first: dict[str, float] = {}  # vehicle → distance to A0 when first seen [m]
        self.factor: dict[str, float] = {}  # vehicle → speed factor when first seen
        self.last_cmd: dict[str, float] = {}
        self.violations: list[str] = []
        self.changes = 0
        self.passed_checked = 0

    def __call__(self, env):
        veh, fleet, cfg = env.conn.vehicle, self.system.fleet, self.system.config
        for vid in veh.getIDList():
            nxt = veh.getNextTLS(vid)
            if vid not in self.first:
                self.first[vid] = nxt[0][2] if nxt else -1.0
                self.factor[vid] = veh.getSpeedFactor(vid)
            if not nxt and fleet.equipped.get(vid):
                self.passed_checked += 1
                if abs(veh.getSpeedFactor(vid) - self.factor[vid]) > 1e-9:
                    self.violations.append(f"{vid}: speed factor not handed back after the light")
        for vid, cmd in fleet.controlled.items():
            nxt = veh.getNextTLS(vid)
            if nxt and nxt[0][2] > self.first[vid] - cfg.insertion_clear_m + 1e-6:
                self.violations.append(f"{vid} advised {self.first[vid] - nxt[0][2]:.1f} m after insertion")
            old = self.last_cmd.get(vid)
            if old is not None and old != cmd:
                self.changes += 1
                if abs(old - cmd) < cfg.hysteresis_mps - 1e-9:
                    self.violations.append(f"{vid}: command changed by {abs(old - cmd):.2f} m/s < hysteresis")
        self.last_cmd = dict(fleet.controlled)


def test_queue_aware_fleet_respects_insertion_clearance_hysteresis_and_speed_factors():
    comps = list(ADVISORY_VARIANTS["queue_aware"]) + ["hysteresis"]
    audits = []

    def make(system):
        audits.append(Audit(system))
        return audits[-1]

    _, system = run(GlosaConfig(advisory=comps, insertion_clear_m=40.0, hysteresis_mps=1.0), make)
    audit = audits[0]
    assert audit.violations == []
    assert system.fleet.stats["advised_vehicle_s"] > 100
    assert audit.changes > 10  # commands do change, by at least the hysteresis
    assert system.fleet.stats["sped_up"] > 0
    assert audit.passed_checked > 50


@pytest.mark.slow
def test_queue_aware_variant_has_fewer_stops_than_the_papers():
    paper, _ = run(GlosaConfig(advisory="paper", range_m=250.0))
    new, _ = run(GlosaConfig(advisory="queue_aware"))
    assert new["stops_per_vehicle"] < paper["stops_per_vehicle"]


def test_a_fixed_time_controller_light_announces_its_plan_by_default():
    import numpy as np

    from forl_ma.envs.tsc.controllers import FixedTimeController

    for driver in ("fixed", "random"):
        env = intersection_v0.parallel_env(seed=0, episode_seconds=SECONDS)
        try:
            system = attach_glosa(env, GlosaConfig())
            ctrl, rng = FixedTimeController(env.signals["A0"]), np.random.default_rng(0)
            horizons = []
            system.channel.publish = _spy(system.channel.publish, horizons)
            _, infos = env.reset()
            while env.agents:
                n = env.action_space("A0").n
                act = ctrl.act(None, infos["A0"]) if driver == "fixed" else int(rng.integers(n))
                _, _, _, _, infos = env.step({"A0": act})
        finally:
            env.close()
        cycle = system.publishers["A0"].cycle_steps
        if driver == "fixed":
            # the current action until the light has followed the plan for a whole cycle, then the plan
            assert set(horizons[:cycle]) == {1} and set(horizons[cycle:]) == {system.publishers["A0"].steps}
            assert system.fleet.stats["wrong_forecast_s"] == 0 and system.fleet.stats["advised_vehicle_s"] > 0
        else:
            assert set(horizons) == {1}


def _spy(publish, horizons):
    def wrapped(message):
        horizons.append(message.horizon)
        return publish(message)

    return wrapped
