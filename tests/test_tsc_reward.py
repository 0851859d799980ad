"""Reward terms on a hand-built scenario (a red light and a countable queue) and by formula."""

import numpy as np
import pytest

from forl_ma.envs import intersection_v0, tsc_v0
from forl_ma.envs.tsc.measurements import SignalMeasurement
from forl_ma.envs.tsc.rewards import DEFAULT_WEIGHTS, reward_terms, weighted_reward

QUEUE_ROUTES = """<routes>
    <vType id="car" vClass="passenger"/>
    {vehicles}
</routes>
"""


def measurement(accels, waiting, co2_mg):
    n = len(accels)
    return SignalMeasurement(
        now=3.0,
        vehicle_lane=np.zeros(n, dtype=np.intp),
        vehicle_distance=np.zeros(n),
        vehicle_accel=np.asarray(accels, dtype=float),
        halting=np.zeros(1),
        vehicles=np.zeros(1),
        outgoing_vehicles=np.zeros(1),
        waiting_veh_s=np.asarray(waiting, dtype=float),
        co2_mg=np.asarray(co2_mg, dtype=float),
        seconds=3,
    )


def test_reward_terms_by_hand():
    # decelerations 4.0 and 3.0 m/s² exceed 2.5 by 1.5 and 0.5; -1.0 and +2.0 do not count
    m = measurement([-4.0, -1.0, -3.0, 2.0], waiting=[6.0, 3.0], co2_mg=[1500.0, 500.0])
    terms = reward_terms(m)
    assert terms == {"waiting": -9.0, "braking": pytest.approx(-2.0), "co2": pytest.approx(-2.0)}
    # default weights 1, 1, 0.1 per g: -9 - 2 - 0.2
    assert weighted_reward(terms) == pytest.approx(-11.2)
    assert weighted_reward(terms, {"waiting": 2.0}, scale=0.5) == pytest.approx(-9.0)
    assert DEFAULT_WEIGHTS == {"waiting": 1.0, "braking": 1.0, "co2": 0.1}


def test_queue_at_red_light_counts_every_waiting_vehicle_second(tmp_path):
    """5 cars from the north held at red: waiting term = -5 veh x 3 s per decision."""
    cars = "\n    ".join(
        f'<vehicle id="c{i}" type="car" depart="{i}" departLane="best" departSpeed="max">'
        f'<route edges="top0A0 top0A0.200.00 A0bottom0"/></vehicle>'
        for i in range(5)
    )
    rou = tmp_path / "queue.rou.xml"
    rou.write_text(QUEUE_ROUTES.format(vehicles=cars))
    env = tsc_v0.parallel_env(
        net_file=intersection_v0.NET_FILE, route_file=str(rou), episode_seconds=120, yellow_time=3
    )
    try:
        env.reset(seed=0)
        sig = env.signals["A0"]
        ew = 2  # E-W through green: north approach red
        assert sig.green_phases[ew][0] == "r"
        t_last = None
        for _ in range(20):  # 60 s: the cars arrive and queue
            obs, rew, _, _, infos = env.step({"A0": ew})
        info = infos["A0"]
        assert info["incoming_halting"].sum() == 5
        halting_sumo = sum(env.conn.lane.getLastStepHaltingNumber(ln) for ln in sig.incoming_lanes)
        assert halting_sumo == 5
        obs, rew, _, _, infos = env.step({"A0": ew})
        terms = infos["A0"]["reward_terms"]
        assert terms["waiting"] == -15.0  # 5 vehicles x 3 s
        assert terms["braking"] == 0.0  # standing still
        assert terms["co2"] < 0.0  # idling engines emit
        assert rew["A0"] == pytest.approx(weighted_reward(terms))
        # occupancy: the north lanes' first cells are occupied, nothing elsewhere
        cells = obs["A0"][4 + 2 + 4 :].reshape(12, 10)
        north = [i for i, ln in enumerate(sig.incoming_lanes) if ln.startswith("top0")]
        expected = np.zeros_like(cells)
        for i, ln in enumerate(sig.incoming_lanes):
            length = env.conn.lane.getLength(ln)
            for v in env.conn.lane.getLastStepVehicleIDs(ln):
                expected[i, int((length - env.conn.vehicle.getLanePosition(v)) // 10)] = 1
        np.testing.assert_array_equal(cells, expected)  # binary: 2 fronts 7.5 m apart can share a cell
        assert cells[north].sum() == cells.sum() >= 2 and cells[north, 0].sum() >= 1
        # volume per approach: only the north approach is non-zero
        vol = obs["A0"][6:10]
        assert vol[list(sig.approaches).index("top0A0.200.00")] > 0 and np.count_nonzero(vol) == 1
        # release: N-S green, the queue discharges
        for _ in range(6):
            obs, rew, _, _, infos = env.step({"A0": 0})
        assert infos["A0"]["incoming_halting"].sum() == 0
        t_last = infos["A0"]["sim_time"]
        assert t_last == 81.0
    finally:
        env.close()
