"""GLOSA in SUMO: the fleet changes speeds only of equipped vehicles in range, messages are
never used before their latency, publishers announce what the light then shows, metrics split
by vehicle group. Real SUMO through libsumo on short intersection_v0 episodes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from forl_ma.envs import intersection_v0
from forl_ma.envs.spec import EnvSpec, build_env
from forl_ma.envs.tsc.controllers import FixedTimeController
from forl_ma.forl import Announcement, FoRLWrapper
from forl_ma.forl.spec import ForecastSpec
from forl_ma.glosa import GlosaConfig, attach_glosa
from forl_ma.glosa.spat import state_green

SECONDS = 240


def make_env(**kwargs):
    kwargs.setdefault("seed", 0)
    kwargs.setdefault("episode_seconds", SECONDS)
    return intersection_v0.parallel_env(**kwargs)


def run_fixed_time(env, wrapper=None, horizon=1):
    """Drive A0 with the fixed-time plan (announced over ``horizon`` steps by the wrapper)."""
    ctrl = FixedTimeController(env.signals["A0"])
    top = wrapper or env
    _, infos = top.reset()
    while top.agents:
        t = infos["A0"]["sim_time"]
        if wrapper is None:
            act = ctrl.act(None, infos["A0"])
        else:
            act = np.array([env.signals["A0"].fixed_time_green(t + 3 * k) for k in range(horizon)])
        _, _, _, _, infos = top.step({"A0": act})
    return infos


class SpeedAudit:
    """Spies on ``vehicle.setSpeed`` and, as a step listener registered after the fleet,
    checks every second whom the fleet commanded."""

    def __init__(self, system, monkeypatch):
        import libsumo

        self.system = system
        self.calls: list[tuple[str, float]] = []  # setSpeed calls of the current second
        self.commanded = 0  # vehicle-seconds with a speed command
        self.limited = 0  # ... of them well below the vehicle's allowed speed
        self.releases = 0
        self.last_cmd: dict[str, float] = {}
        self.violations: list[str] = []
        real = libsumo.vehicle.setSpeed

        def spy(vid, speed):
            self.calls.append((vid, float(speed)))
            return real(vid, speed)

        monkeypatch.setattr(libsumo.vehicle, "setSpeed", spy)

    def __call__(self, env):
        veh, fleet = env.conn.vehicle, self.system.fleet
        ids = set(veh.getIDList())
        for vid, cmd in self.last_cmd.items():  # last second's command was obeyed
            if vid in ids and veh.getSpeed(vid) > cmd + 1e-6:
                self.violations.append(f"{vid} faster than commanded {cmd}")
        self.last_cmd = {}
        for vid, speed in self.calls:
            if speed < 0:  # release
                self.releases += 1
                continue
            self.commanded += 1
            self.last_cmd[vid] = speed
            if not fleet.equipped.get(vid, False):
                self.violations.append(f"{vid} commanded but not equipped")
            nxt = veh.getNextTLS(vid)
            if not nxt or nxt[0][0] != "A0" or nxt[0][2] > self.system.config.range_m:
                self.violations.append(f"{vid} commanded out of range: {nxt}")
            if veh.getSpeedMode(vid) != 31:
                self.violations.append(f"{vid}: speed mode changed")
            if speed < veh.getAllowedSpeed(vid) - 2.0:
                self.limited += 1
        if set(self.last_cmd) != set(fleet.controlled):
            self.violations.append("fleet.controlled disagrees with the commands sent")
        self.calls = []


def test_glosa_changes_speeds_only_of_equipped_vehicles_in_range(monkeypatch):
    env = make_env(sumo_programs={"A0": "static"})
    try:
        system = attach_glosa(env, GlosaConfig(penetration=0.5, range_m=150.0, seed=3))
        audit = env.add_step_listener(SpeedAudit(system, monkeypatch))
        run_fixed_time(env)
        assert audit.violations == []
        assert audit.commanded > 100  # vehicle-seconds under advice
        assert audit.limited > 50  # advice well below the allowed speed
        assert audit.releases > 10
        eq = [v for v, e in system.fleet.equipped.items() if e]
        assert 0.3 < len(eq) / len(system.fleet.equipped) < 0.7
        assert system.fleet.stats["advised_vehicle_s"] == audit.commanded
    finally:
        env.close()


def test_glosa_changes_the_outcome_and_penetration_zero_changes_nothing():
    out = {}
    for name, cfg in (("off", None), ("p0", GlosaConfig(penetration=0.0)), ("p1", GlosaConfig(penetration=1.0))):
        env = make_env(sumo_programs={"A0": "static"})
        try:
            system = attach_glosa(env, cfg) if cfg is not None else None
            run_fixed_time(env)
            out[name] = (env.episode_metrics, system)
        finally:
            env.close()
    off, p0, p1 = out["off"][0], out["p0"][0], out["p1"][0]
    assert {k: p0[k] for k in off} == off  # nobody equipped: bit-identical simulation
    assert p0["unequipped_vehicles"] == off["vehicles"] and p0["equipped_vehicles"] == 0
    assert out["p0"][1].fleet.stats["advised_vehicle_s"] == 0
    assert p1["stops_per_vehicle"] < off["stops_per_vehicle"]
    assert p1["mean_waiting_time_s"] != off["mean_waiting_time_s"]


@pytest.mark.parametrize("latency", [0.0, 4.0])
def test_messages_never_used_before_their_latency(latency):
    env = make_env()
    try:
        system = attach_glosa(env, {"latency_s": latency})
        ages: list[float] = []

        def check(e):
            view = system.fleet.views["A0"]
            if view.message is not None:
                ages.append(e.sim_time - view.message.time)

        env.add_step_listener(check)
        wrapper = FoRLWrapper(env, horizon=5, channel=system.channel, step_length=env.delta_t)
        run_fixed_time(env, wrapper, horizon=5)
        assert ages and min(ages) >= latency - 1e-9
        # with no latency the newest decision is read one second after it was taken
        assert system.fleet.stats["min_message_age_s"] == max(1.0, latency)
        assert system.fleet.stats["wrong_forecast_s"] == 0  # the announced plan was executed
        assert system.publishers["A0"].published == 0  # "auto": the FoRL wrapper announced
    finally:
        env.close()


def test_wrong_forecasts_counted_and_release_mode_releases():
    stats = {}
    for mode in ("replan", "release"):
        env = make_env()
        try:
            system = attach_glosa(env, {"on_wrong": mode})
            wrapper = FoRLWrapper(env, horizon=5, channel=system.channel, step_length=env.delta_t)
            rng = np.random.default_rng(0)
            _, infos = wrapper.reset()
            while wrapper.agents:  # executes a random action, forecasts other random ones
                _, _, _, _, infos = wrapper.step({"A0": rng.integers(0, 4, size=5)})
            stats[mode] = dict(system.fleet.stats)
        finally:
            env.close()
    assert stats["replan"]["wrong_forecast_s"] > 0
    assert stats["release"]["advised_vehicle_s"] < stats["replan"]["advised_vehicle_s"]


@pytest.mark.parametrize("kind", ["fixed_time", "current"])
def test_publishers_announce_what_the_light_shows(kind):
    env = make_env()
    try:
        system = attach_glosa(env, {"publishers": {"A0": kind}, "advisory": "paper"})  # paper: acts on 3 s
        run_fixed_time(env)
        pub = system.publishers["A0"]
        assert pub.published == SECONDS // 3
        assert system.fleet.stats["wrong_forecast_s"] == 0
        assert system.fleet.stats["advised_vehicle_s"] > 0
        if kind == "fixed_time":
            assert pub.steps == 30  # one 90 s cycle of 3 s steps
    finally:
        env.close()


def test_sumo_static_plan_matches_what_sumo_shows():
    env = make_env(sumo_programs={"A0": "static"}, episode_seconds=200)
    try:
        system = attach_glosa(env)
        plan = system.plans["A0"]
        predicted: dict[float, np.ndarray] = {}
        mismatches = []

        def check(e):
            now = e.sim_time
            shown = state_green(e.conn.trafficlight.getRedYellowGreenState("A0"))
            for t0, links in predicted.items():  # what was predicted for [now - 1, now)
                k = int(now - 1 - t0)
                if 0 <= k < links.shape[1] and not np.array_equal(links[:, k], shown):
                    mismatches.append((t0, now))
            predicted[now] = plan.timeline(e.conn, now).links
            for t0 in [t for t in predicted if t < now - 60]:
                del predicted[t0]

        env.add_step_listener(check)
        run_fixed_time(env)
        assert len(predicted) > 10 and mismatches == []
    finally:
        env.close()


def test_metrics_split_by_equipped_and_unequipped():
    env = make_env(emissions_device=True, sumo_programs={"A0": "static"})
    try:
        system = attach_glosa(env, {"penetration": 0.5, "seed": 1})
        run_fixed_time(env)
        split = system.split_metrics()
        n_eq, n_un, n_all = (split[g]["vehicles"] for g in ("equipped", "unequipped", "all"))
        assert n_eq > 0 and n_un > 0 and n_eq + n_un == n_all == len(env.vehicle_records)
        assert math.isclose(
            split["equipped"]["total_co2_kg"] + split["unequipped"]["total_co2_kg"],
            split["all"]["total_co2_kg"],
            rel_tol=1e-9,
        )
        wait = (
            split["equipped"]["mean_waiting_time_s"] * n_eq + split["unequipped"]["mean_waiting_time_s"] * n_un
        ) / n_all
        assert math.isclose(wait, split["all"]["mean_waiting_time_s"], rel_tol=1e-9)
        flat = system.episode_metrics()
        assert flat["equipped_vehicles"] == n_eq and flat["glosa_equipped"] == n_eq
        assert {"equipped_stops_per_vehicle", "unequipped_total_co2_kg", "glosa_advised_vehicle_s"} <= set(flat)
    finally:
        env.close()


def test_equipped_draw_is_seeded():
    def equipped(seed, episodes=1):
        env = make_env(episode_seconds=60)
        try:
            system = attach_glosa(env, {"penetration": 0.5, "seed": seed})
            sets = []
            for _ in range(episodes):
                run_fixed_time(env)
                sets.append(sorted(v for v, e in system.fleet.equipped.items() if e))
            return sets
        finally:
            env.close()

    a, b = equipped(0)[0], equipped(0)[0]
    assert a == b and len(a) > 0
    assert equipped(1)[0] != a
    first, second = equipped(0, episodes=2)
    assert first == a and second != first  # a new draw every episode


@pytest.mark.parametrize(
    "bad, match",
    [
        ({"penetration": 1.5}, "penetration"),
        ({"latency_s": -1.0}, "latency_s"),
        ({"loss": 2.0}, "loss"),
        ({"confidence_tau": -0.1}, "confidence_tau"),
        ({"v_min": 10.0, "v_max": 5.0}, "v_min"),
        ({"range_m": 0.0}, "range_m"),
        ({"on_wrong": "panic"}, "on_wrong"),
        ({"publishers": {"A0": "psychic"}}, "publishers"),
        ({"horizon_cap": 0}, "horizon_cap"),
    ],
)
def test_bad_config_raises(bad, match):
    with pytest.raises((ValueError, TypeError), match=match):
        GlosaConfig.coerce(bad)


def test_bad_attach_raises():
    with pytest.raises(TypeError, match="unknown GLOSA options"):
        GlosaConfig.coerce({"penetraton": 0.5})
    with pytest.raises(TypeError, match="GlosaConfig or a dict"):
        GlosaConfig.coerce(0.5)
    with pytest.raises(TypeError, match="TSCParallelEnv"):
        attach_glosa(object(), {})
    env = make_env()
    try:
        with pytest.raises(ValueError, match="unknown traffic light"):
            attach_glosa(env, {"lights": ["Z9"]})
        with pytest.raises(ValueError, match="sumo_programs"):
            attach_glosa(env, {"publishers": {"A0": "program"}})
        attach_glosa(env, {})
        with pytest.raises(RuntimeError, match="already attached"):
            attach_glosa(env, {})
    finally:
        env.close()


def test_config_round_trips_through_json():
    import json

    cfg = GlosaConfig(penetration=0.3, latency_s=1.0, publishers={"A0": "current"}, horizon_cap=3)
    assert GlosaConfig.coerce(json.loads(json.dumps(cfg.to_dict()))) == cfg
    assert [type(s).__name__ for s in cfg.delivery_stages()] == ["Latency", "HorizonCap"]
    assert GlosaConfig.coerce(None) is None


def test_attach_in_worker_processes_through_build_env():
    import functools
    import pickle

    from forl_ma.agents.vec_env import ParallelVecEnv

    spec = EnvSpec(
        "intersection_v0",
        kwargs={"episode_seconds": 30, "seed": 0},
        glosa={"penetration": 1.0},
        forecast=ForecastSpec(horizon=5, kappa=0.0),
    )
    factory = pickle.loads(pickle.dumps(functools.partial(build_env, spec)))
    vec = ParallelVecEnv([factory, factory], subprocess=True)
    try:
        obs = vec.reset()
        assert obs.shape[0] == 2
        ended = 0
        for _ in range(12):  # through an episode end (auto-reset) in both workers
            obs, _, dones, infos = vec.step(np.array([vec.action_space.sample() for _ in range(2)]))
            ended += int(dones.sum())
        assert ended == 2
    finally:
        vec.close()
    env = factory()  # in this process too: the FoRL wrapper publishes into the GLOSA channel
    try:
        assert env.channel is env.unwrapped.glosa.channel
        env.reset(seed=0)
        env.step({"A0": np.zeros(5, dtype=np.int64)})
        assert env.unwrapped.glosa.channel.last_published == {"A0": 0.0}
    finally:
        env.close()


def test_traci_backend_gives_the_same_advice():
    stats, metrics = [], []
    for backend in ("libsumo", "traci"):
        env = make_env(backend=backend, sumo_programs={"A0": "static"}, episode_seconds=120)
        try:
            system = attach_glosa(env, {"penetration": 0.7, "seed": 2})
            run_fixed_time(env)
            stats.append(dict(system.fleet.stats))
            metrics.append(env.episode_metrics)
        finally:
            env.close()
    assert stats[0] == stats[1] and stats[0]["advised_vehicle_s"] > 0
    finite = [{k: v for k, v in m.items() if v == v} for m in metrics]  # NaN != NaN (no per-vehicle CO2)
    assert finite[0] == finite[1] and set(metrics[0]) == set(metrics[1])


def test_glosa_from_a_json_env_spec():
    """GLOSA options given as JSON (``--glosa '{...}'``) reach the fleet through build_env."""
    import json

    env = build_env(
        EnvSpec(
            "intersection_v0",
            kwargs={"seed": 0, "episode_seconds": 60},
            glosa=json.loads('{"penetration": 1.0, "latency_s": 1.0}'),
            forecast=ForecastSpec(horizon=5, kappa=0.0),
        )
    )
    raw = env.unwrapped
    try:
        assert raw.glosa.config.latency_s == 1.0 and env.channel is raw.glosa.channel
        run_fixed_time(raw, env, horizon=5)
        assert raw.glosa.fleet.stats["min_message_age_s"] >= 1.0
        assert raw.glosa.fleet.stats["advised_vehicle_s"] > 0
    finally:
        env.close()
    plain = build_env(EnvSpec("intersection_v0", kwargs={"seed": 0, "episode_seconds": 9}))
    try:
        assert plain.glosa is None
    finally:
        plain.close()
    with pytest.raises(TypeError, match="unknown GLOSA options"):
        EnvSpec("intersection_v0", glosa={"penetraton": 1.0})
    with pytest.raises(ValueError, match="not an env option"):
        EnvSpec("intersection_v0", kwargs={"glosa": {"penetration": 1.0}})


def test_empty_group_has_nan_means():
    env = make_env(episode_seconds=60, sumo_programs={"A0": "static"})
    try:
        system = attach_glosa(env, {"penetration": 1.0})
        run_fixed_time(env)
        split = system.split_metrics()
        assert split["unequipped"]["vehicles"] == 0 and math.isnan(split["unequipped"]["mean_waiting_time_s"])
        assert split["equipped"]["vehicles"] == split["all"]["vehicles"] > 0
    finally:
        env.close()


def test_confidence_filter_shortens_what_the_fleet_receives():
    delivered = {}
    for tau in (None, 0.5):
        env = make_env(episode_seconds=60)
        try:
            system = attach_glosa(env, {"confidence_tau": tau})
            wrapper = FoRLWrapper(env, horizon=4, channel=system.channel, step_length=env.delta_t)
            _, infos = wrapper.reset()
            while wrapper.agents:
                announced = Announcement(np.array([0, 0, 0, 0]), [1.0, 0.9, 0.4, 0.9])  # step 2 unconfident
                _, _, _, _, infos = wrapper.step({"A0": announced})
            s = system.fleet.stats
            delivered[tau] = s["delivered_steps"] / s["messages"]
        finally:
            env.close()
    assert delivered == {None: 4.0, 0.5: 2.0}  # cut before the first forecast step under tau
