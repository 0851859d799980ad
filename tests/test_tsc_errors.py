"""Bad inputs give clear errors; a dying simulation leaves no orphan and the env recovers."""

import os
import signal
import subprocess
import time

import libsumo
import pytest
from test_tsc_helpers import SINGLE_ROU, pid_alive

from forl_ma.envs import intersection_v0, tsc_v0
from forl_ma.envs.tsc import NetworkError, SimulationError


def test_missing_net_file(tmp_path):
    with pytest.raises(NetworkError, match="not found"):
        tsc_v0.parallel_env(net_file=str(tmp_path / "nope.net.xml"), route_file=SINGLE_ROU)


def test_malformed_net_file(tmp_path):
    bad = tmp_path / "bad.net.xml"
    bad.write_text("<net><edge id='a' from='x'")
    with pytest.raises(NetworkError, match="malformed"):
        tsc_v0.parallel_env(net_file=str(bad), route_file=SINGLE_ROU)


def test_network_without_traffic_lights(tmp_path):
    from sumo import SUMO_HOME

    net = tmp_path / "plain.net.xml"
    subprocess.run(
        [
            os.path.join(SUMO_HOME, "bin", "netgenerate"),
            "--grid",
            "--grid.number",
            "2",
            "--no-warnings",
            "-o",
            str(net),
        ],
        check=True,
        capture_output=True,
    )
    with pytest.raises(NetworkError, match="no traffic lights"):
        tsc_v0.parallel_env(net_file=str(net), route_file=SINGLE_ROU)


def test_missing_route_file_and_no_demand(tmp_path):
    with pytest.raises(NetworkError, match="route file not found"):
        tsc_v0.parallel_env(net_file=intersection_v0.NET_FILE, route_file=str(tmp_path / "x.rou.xml"))
    with pytest.raises(ValueError, match="route_file=... or demand"):
        tsc_v0.parallel_env(net_file=intersection_v0.NET_FILE)
    with pytest.raises(ValueError, match="unknown demand profile"):
        intersection_v0.parallel_env(demand="rush")


def test_bad_options():
    with pytest.raises(ValueError, match="backend"):
        intersection_v0.parallel_env(backend="gpu")
    with pytest.raises(ValueError, match="traci"):
        intersection_v0.parallel_env(render_mode="human")
    with pytest.raises(ValueError, match="render_mode"):
        intersection_v0.parallel_env(render_mode="ascii")
    with pytest.raises(ValueError, match="unknown traffic light"):
        intersection_v0.parallel_env(sumo_programs={"Z": "actuated"})


def test_bad_actions_are_rejected_not_rewritten():
    env = intersection_v0.parallel_env(episode_seconds=30)
    try:
        env.reset(seed=0)
        with pytest.raises(ValueError, match="outside"):
            env.step({"A0": 4})
        with pytest.raises(ValueError, match="outside"):
            env.step({"A0": -1})
        with pytest.raises(ValueError, match="integer"):
            env.step({"A0": 1.5})
        with pytest.raises(ValueError, match="unknown agents"):
            env.step({"A0": 0, "B9": 1})
        with pytest.raises(ValueError, match="no action"):
            env.step({})
        with pytest.raises(TypeError, match="dict"):
            env.step([0])
        env.step({"A0": 1})  # still usable
    finally:
        env.close()


def test_step_before_reset():
    env = intersection_v0.parallel_env(episode_seconds=30)
    try:
        with pytest.raises(SimulationError, match="reset"):
            env.step({"A0": 0})
    finally:
        env.close()


def test_second_libsumo_simulation_in_one_process():
    first = intersection_v0.parallel_env(episode_seconds=30)
    second = intersection_v0.parallel_env(episode_seconds=30)
    try:
        first.reset(seed=0)
        with pytest.raises(SimulationError, match='backend="traci"'):
            second.reset(seed=0)
        first.step({"A0": 0})  # the first is unharmed
        first.close()
        second.reset(seed=0)  # now allowed
        second.step({"A0": 0})
    finally:
        first.close()
        second.close()


def test_libsumo_and_traci_side_by_side():
    a = intersection_v0.parallel_env(episode_seconds=30)
    b = intersection_v0.parallel_env(episode_seconds=30, backend="traci")
    try:
        a.reset(seed=0)
        b.reset(seed=0)
        a.step({"A0": 0})
        b.step({"A0": 0})
    finally:
        a.close()
        b.close()


def test_traci_simulation_killed_mid_episode():
    env = intersection_v0.parallel_env(episode_seconds=300, backend="traci")
    try:
        env.reset(seed=0)
        env.step({"A0": 0})
        pid = env.sim.pid
        os.kill(pid, signal.SIGKILL)
        deadline = time.time() + 10
        while pid_alive(pid) and time.time() < deadline:
            time.sleep(0.05)
        with pytest.raises(SimulationError, match="died"):
            for _ in range(3):
                env.step({"A0": 0})
        assert env.agents == []
        assert not pid_alive(pid)
        with pytest.raises(SimulationError, match="reset"):
            env.step({"A0": 0})
        env.reset(seed=0)  # recovers
        env.step({"A0": 1})
        new_pid = env.sim.pid
    finally:
        env.close()
    assert not pid_alive(new_pid)


def test_libsumo_simulation_closed_behind_the_env():
    env = intersection_v0.parallel_env(episode_seconds=300)
    try:
        env.reset(seed=0)
        env.step({"A0": 0})
        libsumo.close()  # the simulation disappears under the env
        with pytest.raises(SimulationError):
            env.step({"A0": 0})
        env.reset(seed=0)
        env.step({"A0": 0})
    finally:
        env.close()


def test_close_is_idempotent_and_reset_after_close_works():
    env = intersection_v0.parallel_env(episode_seconds=6, demand=300)
    env.reset(seed=0)
    env.close()
    env.close()
    env.reset(seed=0)  # generated files are re-created
    env.step({"A0": 0})
    env.close()
