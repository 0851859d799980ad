"""Coupled learners: ForecastSharingWrapper encodes other agents' delivered forecasts with the
declared shapes, composes with the FoRL wrapper in both orders, respects channel latency, and
passes the PettingZoo parallel and AEC API tests (toy env and arterial_v0 in SUMO)."""

from __future__ import annotations

import numpy as np
import pytest
from pettingzoo.test import api_test, parallel_api_test
from pettingzoo.utils import parallel_to_aec

from forl_ma.channels import Channel, Forecast, Latency
from forl_ma.coupling.forecast_sharing import ForecastSharingWrapper, upstream_neighbours
from forl_ma.forl import FoRLWrapper
from forl_ma.testing.toy_envs import ToyEnv


def toy(length=6):
    return ToyEnv(length=length, agents=("d1", "d2"))  # Discrete(3) each, obs Box(2), sim_time = 3 t


def one_hot(actions, n=3):
    out = []
    for a in actions:
        v = [0.0] * n
        if a is not None:
            v[a] = 1.0
        out += v
    return out


def test_encoding_hand_computed_with_forl_outermost():
    ch = Channel()
    share = ForecastSharingWrapper(toy(), ch, {"d2": ["d1"]}, horizon=3, step_length=3.0)
    env = FoRLWrapper(share, horizon=4, channel=ch, step_length=3.0)
    # d2: 2 obs + (3 slots x 3 actions + flag) + FoRL feedback (L - 1 = 3 slots x 3)
    assert share.observation_space("d2").shape == (2 + 10,)
    assert env.observation_space("d2").shape == (2 + 10 + 9,)
    # uniform spaces (parameter sharing): d1 gets the same slot, always empty
    assert share.observation_space("d1") == share.observation_space("d2")
    obs, _ = env.reset(seed=0)
    assert obs["d2"][2:12].tolist() == [0.0] * 9 + [1.0]  # nothing delivered yet
    obs, *_ = env.step({"d1": np.array([1, 2, 0, 1]), "d2": np.array([0, 0, 0, 0])})
    # at now = 3 s the message of t = 0 announces d1's actions for 3, 6, 9 s: 2, 0, 1
    assert obs["d2"][2:12].tolist() == one_hot([2, 0, 1]) + [0.0]
    assert env.observation_space("d2").contains(obs["d2"])
    obs, *_ = env.step({"d1": np.array([2, 2, 2, 2]), "d2": np.array([0, 0, 0, 0])})
    assert obs["d2"][2:12].tolist() == one_hot([2, 2, 2]) + [0.0]
    assert obs["d1"][2:12].tolist() == [0.0] * 9 + [1.0]  # d1 receives nothing


def test_non_uniform_keeps_unlisted_agents_unchanged():
    share = ForecastSharingWrapper(toy(), Channel(), {"d2": ["d1"]}, horizon=3, step_length=3.0, uniform=False)
    assert share.observation_space("d1").shape == (2,)
    assert share.observation_space("d2").shape == (12,)
    obs, _ = share.reset(seed=0)
    assert obs["d1"].shape == (2,) and obs["d2"].shape == (12,)


def test_both_orders_give_the_same_neighbour_encoding():
    acts = [np.array([1, 2, 0]), np.array([0, 1, 1]), np.array([2, 2, 0])]
    ch1, ch2 = Channel(), Channel()
    inner = FoRLWrapper(
        ForecastSharingWrapper(toy(), ch1, {"d2": ["d1"]}, horizon=2, step_length=3.0),
        horizon=3,
        channel=ch1,
        step_length=3.0,
    )
    outer = ForecastSharingWrapper(
        FoRLWrapper(toy(), horizon=3, channel=ch2, step_length=3.0), ch2, {"d2": ["d1"]}, horizon=2, step_length=3.0
    )
    inner.reset(seed=0), outer.reset(seed=0)
    for a in acts:
        o1, *_ = inner.step({"d1": a, "d2": a})
        o2, *_ = outer.step({"d1": a, "d2": a})
        enc1 = o1["d2"][2 : 2 + 7]  # inner: env obs, neighbour encoding, own feedback
        enc2 = o2["d2"][-7:]  # outer: FoRL obs (env obs + feedback), neighbour encoding
        assert enc1.tolist() == enc2.tolist()
        assert enc1.tolist() == one_hot(list(a[1:3])) + [0.0]


def test_latency_delays_what_the_neighbour_sees():
    ch = Channel([Latency(4.0)])
    env = FoRLWrapper(
        ForecastSharingWrapper(toy(), ch, {"d2": ["d1"]}, horizon=2, step_length=3.0),
        horizon=3,
        channel=ch,
        step_length=3.0,
    )
    env.reset(seed=0)
    zero = np.zeros(3, dtype=np.int64)
    obs, *_ = env.step({"d1": np.array([1, 2, 0]), "d2": zero})  # published at 0, arrives at 4
    assert obs["d2"][2:9].tolist() == [0.0] * 6 + [1.0]  # at now = 3: not arrived
    obs, *_ = env.step({"d1": np.array([0, 0, 0]), "d2": zero})  # published at 3, arrives at 7
    # at now = 6 only the message of t = 0 has arrived: its steps for 6 s and 9 s: 0, (none)
    assert obs["d2"][2:9].tolist() == one_hot([0, None]) + [0.0]


def test_stale_message_sets_the_nothing_delivered_flag():
    ch = Channel()
    share = ForecastSharingWrapper(toy(), ch, {"d2": ["d1"]}, horizon=2, step_length=3.0)
    share.reset(seed=0)
    ch.publish(Forecast("d1", 0.0, 3.0, [1]))  # covers [0, 3) only
    obs, *_ = share.step({"d1": 0, "d2": 0})  # now = 3
    assert obs["d2"][2:].tolist() == [0.0] * 6 + [1.0]
    assert share.encode("d2", None).tolist() == [0.0] * 6 + [1.0]


def test_parallel_and_aec_api_on_toy():
    def make():
        ch = Channel()
        return FoRLWrapper(
            ForecastSharingWrapper(toy(length=8), ch, {"d2": ["d1"], "d1": ["d2"]}, horizon=3, step_length=3.0),
            horizon=3,
            channel=ch,
            step_length=3.0,
        )

    parallel_api_test(make(), num_cycles=20)
    api_test(parallel_to_aec(make()), num_cycles=20)


@pytest.mark.parametrize("api", ["parallel", "aec"])
def test_api_on_arterial_with_forl_signals(api):
    from forl_ma.envs import arterial_v0

    raw = arterial_v0.parallel_env(episode_seconds=45)
    try:
        agents = raw.possible_agents
        share = ForecastSharingWrapper(raw, None, upstream_neighbours(agents), horizon=5)
        env = FoRLWrapper(share, horizon=5, channel=share.channel, step_length=raw.delta_t)
        n = raw.action_space(agents[0]).n
        base = raw.observation_space(agents[0]).shape[0]
        middle = agents[1]  # two neighbours
        assert share.observation_space(middle).shape == (base + 2 * (5 * n + 1),)
        assert env.observation_space(middle).shape == (base + 2 * (5 * n + 1) + 4 * n,)
        if api == "parallel":
            parallel_api_test(env, num_cycles=20)
            obs, _ = env.reset(seed=0)
            for _ in range(3):
                obs, *_ = env.step({a: np.full(5, 1) for a in env.agents})
            enc = obs[middle][base : base + 2 * (5 * n + 1)]
            # both neighbours announced phase 1 for every step: slots 0..3 known, slot 4 beyond
            expected = (one_hot([1, 1, 1, 1, None], n) + [0.0]) * 2
            assert enc.tolist() == expected
            for a in agents:
                assert obs[a].shape == env.observation_space(a).shape and obs[a].dtype == np.float32
            # the ends have one neighbour: their second slot is empty (flag set)
            end = obs[agents[0]][base : base + 2 * (5 * n + 1)]
            assert end.tolist() == one_hot([1, 1, 1, 1, None], n) + [0.0] + [0.0] * 5 * n + [1.0]
            assert all(env.observation_space(a) == env.observation_space(agents[0]) for a in agents)  # sharing
        else:
            api_test(parallel_to_aec(env), num_cycles=15)
    finally:
        raw.close()


def test_uses_the_glosa_channel_of_the_env():
    from forl_ma.envs import arterial_v0
    from forl_ma.glosa import attach_glosa

    raw = arterial_v0.parallel_env(episode_seconds=12)
    try:
        system = attach_glosa(raw, {"penetration": 1.0})
        share = ForecastSharingWrapper(raw, system.channel, {"B0": ["A0"]}, horizon=2)
        assert share.channel is raw.glosa.channel
        env = FoRLWrapper(share, horizon=3, channel=share.channel, step_length=raw.delta_t)
        env.reset(seed=0)
        obs, *_ = env.step({a: np.array([2, 3, 0]) for a in env.agents})
        n = raw.action_space("A0").n
        base = raw.observation_space("B0").shape[0]
        assert obs["B0"][base : base + 2 * n + 1].tolist() == one_hot([3, 0], n) + [0.0]
        assert raw.glosa.publishers["A0"].published == 0  # the FoRL wrapper announced A0
    finally:
        raw.close()


def test_bad_inputs_raise():
    with pytest.raises(ValueError, match="unknown agent"):
        ForecastSharingWrapper(toy(), Channel(), {"zz": ["d1"]})
    with pytest.raises(ValueError, match="unknown sender"):
        ForecastSharingWrapper(toy(), Channel(), {"d2": ["zz"]})
    with pytest.raises(ValueError, match="itself"):
        ForecastSharingWrapper(toy(), Channel(), {"d2": ["d2"]})
    with pytest.raises(ValueError, match="twice"):
        ForecastSharingWrapper(toy(), Channel(), {"d2": ["d1", "d1"]})
    with pytest.raises(ValueError, match="horizon"):
        ForecastSharingWrapper(toy(), Channel(), {"d2": ["d1"]}, horizon=0)
    with pytest.raises(ValueError, match="step_length"):
        ForecastSharingWrapper(toy(), Channel(), {"d2": ["d1"]}, step_length=-3.0)
    with pytest.raises(TypeError, match="Discrete"):
        ForecastSharingWrapper(ToyEnv(agents=("d1", "c")), Channel(), {"d1": ["c"]})
    with pytest.raises(TypeError, match="Channel"):
        ForecastSharingWrapper(toy(), object(), {"d2": ["d1"]})
    share = ForecastSharingWrapper(toy(), Channel(), {"d2": ["d1"]}, horizon=1, step_length=3.0)
    share.reset()
    share.channel.publish(Forecast("d1", 0.0, 3.0, [0, 7]))  # outside Discrete(3)
    with pytest.raises(ValueError, match="outside Discrete"):
        share.step({"d1": 0, "d2": 0})


def test_upstream_neighbours():
    assert upstream_neighbours(["A0", "B0", "C0"]) == {"A0": ["B0"], "B0": ["A0", "C0"], "C0": ["B0"]}
    assert upstream_neighbours(["A0"]) == {"A0": []}


def test_coupled_forl_signals_train_on_arterial():
    import functools
    import pickle

    from forl_ma.agents.forl_ppo import FoRLPPO
    from forl_ma.agents.vec_env import ParallelVecEnv
    from forl_ma.envs.spec import EnvSpec, SharingSpec, build_env
    from forl_ma.forl.spec import ForecastSpec

    spec = EnvSpec(
        "arterial_v0",
        kwargs={"episode_seconds": 60, "reward_scale": 0.01},
        sharing=SharingSpec(horizon=3),
        forecast=ForecastSpec(horizon=3, kappa=0.1),
    )
    factory = functools.partial(build_env, spec)
    factory = pickle.loads(pickle.dumps(factory))
    vec = ParallelVecEnv([factory], subprocess=False)
    try:
        assert vec.num_envs == 3  # three lights share one policy
        model = FoRLPPO(
            "MlpPolicy",
            vec,
            horizon=3,
            lam=0.5,
            n_steps=16,
            batch_size=16,
            n_epochs=1,
            seed=0,
            policy_kwargs={"net_arch": [32]},
        )
        model.learn(48)
        channel = vec.get_attr("channel")[0]  # the FoRL wrapper's channel is the sharing wrapper's
        assert set(channel.receivers) == {"coupled:A0", "coupled:B0", "coupled:C0"}
        assert channel.latest("coupled:B0", "A0", now=1e9) is not None  # A0's announcements reached B0
    finally:
        vec.close()
    assert model.num_timesteps >= 48
