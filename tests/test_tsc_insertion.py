"""Vehicles SUMO has not inserted: the insertion backlog, the empty-episode warning, and
SUMO's own warnings on request."""

import warnings

import pytest

from forl_ma.envs import intersection_v0
from forl_ma.envs.tsc.insertion import EmptyEpisodeWarning


def burst_routes(tmp_path, n=40):
    """``n`` vehicles all due at t = 0 on one approach: SUMO inserts them a few per second."""
    trips = "".join(f'    <trip id="v{i}" depart="0" from="bottom0A0" to="A0top0"/>\n' for i in range(n))
    path = tmp_path / "burst.rou.xml"
    path.write_text(f"<routes>\n{trips}</routes>\n")
    return str(path)


def run(env):
    _, infos = env.reset(seed=0)
    seen = [infos["A0"]["metrics"]]
    while env.agents:
        _, _, _, _, infos = env.step({"A0": 0})
        seen.append(infos["A0"]["metrics"])
    return seen, infos


def test_backlog_counts_the_vehicles_due_but_not_inserted(tmp_path):
    env = intersection_v0.parallel_env(route_file=burst_routes(tmp_path, 40), episode_seconds=15)
    try:
        seen, infos = run(env)
    finally:
        env.close()
    # every vehicle is either inserted or waiting to be: inserted + backlog = 40 at every decision
    assert all(m["departed"] + m["insertion_backlog"] == 40 for m in seen[1:])
    assert seen[1]["insertion_backlog"] > 20  # one lane takes only a few vehicles per second
    em = infos["A0"]["episode_metrics"]
    assert em["insertion_backlog"] == seen[-1]["insertion_backlog"] > 0  # never inserted in 15 s
    assert em["vehicles"] + em["insertion_backlog"] == 40
    assert em["max_insertion_backlog"] == max(m["insertion_backlog"] for m in seen)


def test_no_backlog_when_everything_got_in():
    env = intersection_v0.parallel_env(episode_seconds=60)
    try:
        _, infos = run(env)
    finally:
        env.close()
    em = infos["A0"]["episode_metrics"]
    assert em["vehicles"] > 0 and em["insertion_backlog"] == 0


def test_an_episode_without_vehicles_warns():
    # the shipped routes end at 3600 s: an episode begun later inserts nothing
    env = intersection_v0.parallel_env(begin_seconds=7200, episode_seconds=30)
    try:
        with pytest.warns(EmptyEpisodeWarning, match="inserted no vehicle.*set begin_seconds"):
            _, infos = run(env)
        assert infos["A0"]["episode_metrics"]["vehicles"] == 0
    finally:
        env.close()
    env = intersection_v0.parallel_env(episode_seconds=30)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", EmptyEpisodeWarning)
            run(env)  # vehicles came: no warning
    finally:
        env.close()


@pytest.mark.parametrize("shown", [True, False])
def test_sumo_warnings_are_shown_on_request(tmp_path, capfd, shown):
    routes = tmp_path / "warn.rou.xml"  # SUMO warns: the arrival position is beyond the edge
    routes.write_text('<routes><trip id="v" depart="0" from="bottom0A0" to="A0top0" arrivalPos="900"/></routes>\n')
    env = intersection_v0.parallel_env(route_file=str(routes), episode_seconds=3, sumo_warnings=shown)
    try:
        capfd.readouterr()
        run(env)
    finally:
        env.close()
    err = capfd.readouterr().err
    assert ("will not be able to arrive" in err) is shown
