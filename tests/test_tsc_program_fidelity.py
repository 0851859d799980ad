"""The network's own program as SUMO runs it: offsets and all-red phases.

The fixed-time controller is checked against SUMO running the same program itself (libsumo),
second by second, on the shipped intersection with a program that has an offset and all-red
phases.
"""

import re

import pytest

from forl_ma.envs import intersection_v0, tsc_v0
from forl_ma.envs.tsc.controllers import FixedTimeController
from forl_ma.envs.tsc.shipped import shipped_files
from forl_ma.envs.tsc.signal_rules import program_all_red
from forl_ma.envs.tsc.simulation import Simulation
from forl_ma.envs.tsc.sumo_command import base_sumo_args
from forl_ma.envs.tsc.traffic_signal import Link, ProgramPhase, TrafficSignal

G0, G1 = "GGGgrrrrGGGgrrrr", "rrrrGGGgrrrrGGGg"
Y0, Y1 = "yyyyrrrryyyyrrrr", "rrrryyyyrrrryyyy"
RED = "r" * 16
#: the env starts every light on its first green; SUMO's program (offset 20 s) is then in its
#: second green, so the env's first change runs until the program's next switch (t = 35 s)
SETTLED_S = 40
#: two greens, each followed by 3 s yellow and 2 s all-red; cycle 65 s; offset 20 s
PROGRAM = [(G0, 30), (Y0, 3), (RED, 2), (G1, 25), (Y1, 3), (RED, 2)]


def program_net(tmp_path, offset=20, program=PROGRAM):
    """The shipped intersection with its light's program replaced (offset [s], phases)."""
    net, routes = shipped_files("intersection")
    text = open(net).read()
    phases = "".join(f'        <phase duration="{d}" state="{s}"/>\n' for s, d in program)
    logic = f'<tlLogic id="A0" type="static" programID="0" offset="{offset}">\n{phases}    </tlLogic>'
    text, n = re.subn(r'<tlLogic id="A0".*?</tlLogic>', logic, text, flags=re.S)
    assert n == 1
    path = tmp_path / "offset.net.xml"
    path.write_text(text)
    return str(path), routes


def sumo_own_states(net, routes, seconds):
    """SUMO running the net's program itself: (state, phase index) during each second [t, t+1)."""
    sim = Simulation(base_sumo_args(net, routes, seed=0, time_to_teleport=300))
    try:
        out = []
        for _ in range(seconds):
            sim.step()  # the state read after the step is the one the step was simulated with
            out.append((sim.conn.trafficlight.getRedYellowGreenState("A0"), sim.conn.trafficlight.getPhase("A0")))
        return out
    finally:
        sim.close()


def fixed_time_states(net, routes, seconds, **kw):
    """The env driven by FixedTimeController with 1 s decisions: (decision, state) per second."""
    env = tsc_v0.parallel_env(net_file=net, route_file=routes, delta_t=1, episode_seconds=seconds, **kw)
    try:
        ctrl = FixedTimeController(env.signals["A0"])
        _, infos = env.reset(seed=0)
        out = []
        while env.agents:
            a = ctrl.act(None, infos["A0"])
            _, _, _, _, infos = env.step({"A0": a})
            out.append((a, infos["A0"]["signal_state"]))
        return env.signals["A0"], out
    finally:
        env.close()


def test_fixed_time_reproduces_sumos_own_program_second_by_second(tmp_path):
    net, routes = program_net(tmp_path, offset=20)
    seconds = 300
    reference = sumo_own_states(net, routes, seconds)
    sig, env_states = fixed_time_states(net, routes, seconds)
    assert sig.program_offset == 20 and (sig.yellow_time, sig.all_red_time) == (3, 2)
    ours = [s for _, s in env_states[SETTLED_S:]]
    theirs = [s for s, _ in reference[SETTLED_S:]]
    assert ours == theirs  # yellow and all-red included, every second
    assert RED in ours and Y0 in ours and Y1 in ours


def test_fixed_time_decisions_follow_the_offset_from_the_first_second(tmp_path):
    """Each decision is the green SUMO's program shows (or leads to) during that second — the
    controller that ignored the offset disagreed with 62 of 100 three-second decisions here."""
    net, routes = program_net(tmp_path, offset=20)
    seconds = 200
    reference = sumo_own_states(net, routes, seconds)
    sig, env_states = fixed_time_states(net, routes, seconds)
    program_green = [sig.program_green_index[phase] for _, phase in reference]
    decisions = [sig.fixed_time_green(float(t)) for t in range(seconds)]
    assert decisions == program_green
    # the controller's choices (masked while the env's first change runs) are those greens
    assert [a for a, _ in env_states][SETTLED_S:] == program_green[SETTLED_S:]


@pytest.mark.parametrize("offset", [0, 20, 64, -10])
def test_fixed_time_green_is_sumos_cycle_position(offset):
    program = [ProgramPhase(s, d) for s, d in PROGRAM]
    links = [Link(i, f"in_{i}", f"out_{i}") for i in range(16)]
    sig = TrafficSignal("A0", program, links, {f"in_{i}": 100.0 for i in range(16)}, program_offset=offset)
    # green 0 shows during cycle positions [0, 30), its yellow/all-red until 35, green 1 until 60
    for t in range(-5, 200):
        pos = (t - offset) % 65
        assert sig.fixed_time_green(float(t)) == (0 if pos < 30 or pos >= 60 else 1), t


def test_program_all_red():
    assert program_all_red(PROGRAM) == 2
    assert program_all_red([(G0, 30), (Y0, 3), (G1, 30), (Y1, 3)]) == 0  # none
    # red + red-yellow before the green: one 4 s clearance
    assert program_all_red([("GGrr", 30), ("yyrr", 3), ("rrrr", 2), ("rruu", 2), ("rrGG", 30), ("rryy", 3)]) == 4
    # a ramp meter's long red leads to a yellow, not from a yellow to a green: no clearance
    assert program_all_red([("y", 3), ("G", 10000), ("y", 3), ("r", 10000)]) == 0
    assert program_all_red([("GGrr", 30), ("yyrr", 3), ("rrrr", 1), ("rrGG", 30), ("rryy", 3), ("rrrr", 2)]) == 2


def test_all_red_none_takes_the_networks_and_an_explicit_value_wins(tmp_path):
    net, routes = program_net(tmp_path, offset=0)
    for kwargs, expected in (({}, 2), ({"all_red_time": 0}, 0), ({"all_red_time": 1}, 1)):
        env = tsc_v0.parallel_env(net_file=net, route_file=routes, **kwargs)
        try:
            assert env.signals["A0"].all_red_time == expected
            assert env.signals["A0"].transition(0, 1) == ([(Y0, 3), (RED, expected)] if expected else [(Y0, 3)])
        finally:
            env.close()
    # the shipped envs keep all_red_time=0 unless told otherwise (their programs have no all-red)
    env = intersection_v0.parallel_env(all_red_time=None)
    try:
        assert env.signals["A0"].all_red_time == 0
    finally:
        env.close()
