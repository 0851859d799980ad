"""The FoRL core: the action layout (eq. 4-7) by hand, IF(h) online (ledger) = offline
(probes), the shared accumulator, the wrapper's ForecastSpec settings, its clear errors, the
all-or-nothing step and the Dict observation layout."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from pettingzoo.utils.conversions import parallel_to_aec
from stable_baselines3.common.vec_env import DummyVecEnv

from forl_ma.agents.forl_ppo import FoRLPPO, infer_horizon
from forl_ma.agents.vec_env import ParallelVecEnv
from forl_ma.forl import (
    ActionLayout,
    Announcement,
    ForecastSpec,
    ForecastStats,
    FoRLWrapper,
    IFWindow,
    PrimitiveAction,
    rc_weights,
)
from forl_ma.probes.dataset import ActionSpec
from forl_ma.probes.metrics import internal_forecast
from forl_ma.testing.toy_envs import ToyEnv

# ---------------------------------------------------------------- layout (eq. 4-7), by hand


def test_discrete_layout_split_feedback_and_weights_by_hand():
    lay = ActionLayout(spaces.Discrete(3), 4)
    assert lay.action_space() == spaces.MultiDiscrete([3, 3, 3, 3])  # eq. 5
    executed, forecasts, full = lay.split(np.array([2, 0, 1, 1]))
    assert executed == 2 and forecasts == [0, 1, 1] and full.dtype == np.int64
    # eq. 7: one-hot per slot of the 3 forecasts -> [1,0,0 | 0,1,0 | 0,1,0]
    np.testing.assert_array_equal(lay.encode_feedback([0, 1, 1]), [1, 0, 0, 0, 1, 0, 0, 1, 0])
    np.testing.assert_array_equal(lay.encode_feedback(None), np.zeros(9))
    batch = np.array([[2, 0, 1, 1], [1, 2, 2, 0]])
    np.testing.assert_array_equal(lay.executed(batch), [2, 1])
    np.testing.assert_array_equal(
        lay.encode_feedback_batch(lay.forecasts(batch)), [[1, 0, 0, 0, 1, 0, 0, 1, 0], [0, 0, 1, 0, 0, 1, 1, 0, 0]]
    )
    np.testing.assert_allclose(lay.rc_weights(0.5, 0.5), [0.5, 0.25, 0.125])  # κβ^{k-1}, eq. 8
    np.testing.assert_allclose(lay.decay_weights(0.5), [1.0, 0.5, 0.25])  # β^{k-1}, eq. 9


def test_continuous_layout_split_feedback_and_bounds_by_hand():
    lay = ActionLayout(spaces.Box(np.array([-1.0, 0.5]), np.array([1.0, 2.0]), dtype=np.float32), 3)
    box = lay.action_space()  # eq. 6: L tiles of the primitive bounds
    np.testing.assert_array_equal(box.low, [-1, 0.5, -1, 0.5, -1, 0.5])
    a = np.array([0.1, 0.6, 0.2, 0.7, -0.3, 1.9], np.float32)
    executed, forecasts, full = lay.split(a)
    np.testing.assert_allclose(executed, [0.1, 0.6])
    assert forecasts.shape == (2, 2) and full.shape == (3, 2)
    np.testing.assert_allclose(lay.encode_feedback(forecasts), [0.2, 0.7, -0.3, 1.9])
    fb = lay.feedback_space()  # widened to include 0, the value after reset
    np.testing.assert_array_equal(fb.low, [-1, 0, -1, 0])
    np.testing.assert_array_equal(fb.high, [1, 2, 1, 2])
    np.testing.assert_allclose(lay.executed(np.stack([a, a])), [[0.1, 0.6], [0.1, 0.6]])
    assert lay.encode_feedback_batch(lay.forecasts(np.stack([a, a]))).shape == (2, 4)
    with pytest.raises(ValueError, match="outside its space"):
        lay.split(np.array([0, 0, 0, 0, 0, 5.0]))
    assert ActionLayout.from_augmented(box, 3).primitive == lay.primitive


def test_primitive_action_is_the_probes_action_spec_and_reads_old_manifests():
    assert ActionSpec is PrimitiveAction
    old = {"kind": "continuous", "n": 0, "dim": 2, "low": [-1.0, -1.0], "high": [1.0, 1.0]}
    spec = PrimitiveAction.from_json(old)
    assert spec == PrimitiveAction.of(spaces.Box(-1, 1, (2,), np.float32)) and spec.to_json() == old
    assert PrimitiveAction.from_json({"kind": "discrete", "n": 4}).size == 4
    with pytest.raises(TypeError, match="agent 'x'.*Discrete or flat float Box"):
        PrimitiveAction.of(spaces.MultiBinary(3), "x")


# ---------------------------------------------------------------- IF(h): online = offline


def _rollout(agent, episodes=4, L=4, seed=0):
    """Announcements from a half-consistent random policy; returns online IF, recorded data."""
    env = FoRLWrapper(ToyEnv(length=9, agents=(agent,)), horizon=L, kappa=0.1, beta=0.5)
    rng = np.random.default_rng(seed)
    online = ForecastStats()
    forecasts, actions, episode = [], [], []
    plan = None
    for ep in range(episodes):
        env.reset(seed=ep)
        while env.agents:
            if agent == "d":
                a = (
                    rng.integers(0, 3, size=L)
                    if plan is None or rng.random() < 0.4
                    else np.r_[plan[1:], rng.integers(3)]
                )
            else:
                a = rng.uniform(-1, 1, size=2 * L).astype(np.float32)
            plan = a
            _, _, _, _, info = env.step({agent: a})
            online.add_info(info[agent])
            forecasts.append(info[agent]["forecast"])
            actions.append(info[agent]["forecast"][0])
            episode.append(ep)
    return online, np.array(forecasts), np.array(actions), np.array(episode)


def test_ledger_if_equals_offline_if_on_recorded_episodes_discrete():
    online, f, a, ep = _rollout("d")
    rates = online.rates()
    assert sorted(rates) == [2, 3, 4] and online.prefix == "IF"
    assert 0.0 < rates[2] < 1.0  # neither trivial outcome
    for h in (2, 3, 4):
        assert rates[h] == internal_forecast(f, a, ep, h)
        assert online.count(h) == 4 * (9 - h + 1)  # every window inside an episode, none across


def test_ledger_err_equals_offline_err_on_recorded_episodes_continuous():
    online, f, a, ep = _rollout("c")
    assert online.prefix == "ERR"
    for h in (2, 3, 4):
        assert online.rates()[h] == pytest.approx(internal_forecast(f, a, ep, h), rel=1e-12)


def test_if_window_fold_by_hand():
    w = IFWindow(discrete=True)
    assert w.extend(w.start(), 0.0) and not w.extend(w.extend(w.start(), 0.0), 1.0)  # one miss ends a hit
    np.testing.assert_array_equal(
        w.over(np.array([[0, 1, 2], [0, 1, 1]]), np.array([[0, 1, 2], [0, 1, 2]])), [True, False]
    )
    c = IFWindow(discrete=False)
    out = c.over(np.array([[[0, 0], [3, 4]]], float), np.array([[[0, 0], [0, 0]]], float))
    np.testing.assert_allclose(out, [5.0])  # ‖(3,4)‖₂


def test_forecast_stats_mean_per_horizon():
    s = ForecastStats()
    s.add_info({"forecast_hits": {2: True, 3: False}})
    s.add_info({"forecast_hits": {2: False}})
    s.add_info({"r_env": 1.0})  # no outcomes: nothing added
    assert s.rates() == {2: 0.5, 3: 0.0} and s.prefix == "IF"
    s.add_info({"forecast_errors": {2: 0.5}})
    assert s.prefix == "ERR"


# ---------------------------------------------------------------- settings and errors


def test_wrapper_takes_a_forecast_spec_and_keywords_build_the_same():
    spec = ForecastSpec(horizon=3, kappa=0.5, beta=0.5)
    a, b = FoRLWrapper(ToyEnv(), spec), FoRLWrapper(ToyEnv(), horizon=3, kappa=0.5, beta=0.5)
    assert a.spec == b.spec == spec and a.forecast_spec is a.spec
    assert (b.horizon, b.kappa, b.beta, b.feedback) == (3, 0.5, 0.5, True)
    assert FoRLWrapper(ToyEnv()).spec == ForecastSpec()  # the defaults' one home
    np.testing.assert_allclose(rc_weights(3, 0.5, 0.5), [0.5, 0.25])
    with pytest.raises(TypeError, match="either spec or its fields"):
        FoRLWrapper(ToyEnv(), spec, kappa=0.1)
    with pytest.raises(TypeError, match="ForecastSpec"):
        FoRLWrapper(ToyEnv(), 3)
    with pytest.raises(TypeError, match="horizn"):
        FoRLWrapper(ToyEnv(), horizn=3)


@pytest.mark.parametrize(
    "build, error, match",
    [
        (lambda: FoRLWrapper(ToyEnv(), horizon=2, agents=[]), ValueError, "agents is empty"),
        (lambda: FoRLWrapper(ToyEnv(), horizon=2, agents=["d", "d"]), ValueError, r"\['d'\] more than once"),
        (lambda: FoRLWrapper(parallel_to_aec(ToyEnv()), horizon=2), TypeError, "AEC env 'toy_v0'.*aec_to_parallel"),
        (lambda: FoRLWrapper(ToyEnv(), horizon=2, kappa="0.1"), TypeError, "kappa must be a number"),
        (lambda: FoRLWrapper(ToyEnv(), horizon=2, obs_layout="image"), ValueError, "obs_layout"),
    ],
)
def test_bad_construction_names_the_problem(build, error, match):
    with pytest.raises(error, match=match):
        build()


def test_stepping_before_reset_is_a_clear_error():
    env = FoRLWrapper(ToyEnv(), horizon=2)
    with pytest.raises(RuntimeError, match="before reset"):
        env.step({"d": np.array([0, 0]), "c": np.zeros(4, np.float32)})


def test_trainer_horizon_must_agree_with_the_env():
    venv = ParallelVecEnv([lambda: FoRLWrapper(ToyEnv(agents=("d",)), horizon=3)])
    with pytest.raises(ValueError, match="horizon=2 disagrees.*L=3"):
        FoRLPPO("MlpPolicy", venv, horizon=2, n_steps=8)
    venv.close()
    venv = ParallelVecEnv([lambda: FoRLWrapper(ToyEnv(agents=("c",)), horizon=3)])  # Box(3·2)
    with pytest.raises(ValueError, match="horizon=2 disagrees"):
        FoRLPPO("MlpPolicy", venv, horizon=2, n_steps=8)
    assert FoRLPPO("MlpPolicy", venv, n_steps=8).horizon == 3  # read from the env when not given
    venv.close()
    # without an env to ask: MultiDiscrete slots, Box length L·d and L-periodic bounds
    with pytest.raises(ValueError, match="L=3 slots"):
        infer_horizon(spaces.MultiDiscrete([4, 4, 4]), 2)
    with pytest.raises(ValueError, match="not L·d"):
        infer_horizon(spaces.Box(-1, 1, (6,)), 4)
    tiled = spaces.Box(np.tile([-1.0, -2.0], 3), np.tile([1.0, 2.0], 3))  # L=3, d=2
    with pytest.raises(ValueError, match="not L tiles"):
        infer_horizon(tiled, 2)


def test_rejected_step_changes_nothing_and_a_corrected_retry_works():
    published = []

    class Recorder:
        def publish(self, message):
            published.append(message)

    inner = ToyEnv(length=5)
    env = FoRLWrapper(inner, horizon=3, kappa=1.0, channel=Recorder())
    env.reset(seed=0)
    env.step({"d": np.array([1, 2, 0]), "c": np.zeros(6, np.float32)})
    assert len(published) == 2 and len(inner.received) == 1
    bad_c = np.array([0, 0, np.nan, 0, 0, 0], np.float32)  # 'd' is valid and comes first
    for actions in (
        {"d": np.array([2, 0, 0]), "c": bad_c},
        {"d": Announcement(np.array([2, 0, 0]), [0.5, 2.0, 0.5]), "c": np.zeros(6, np.float32)},
    ):
        with pytest.raises(ValueError):
            env.step(actions)
        assert len(published) == 2 and len(inner.received) == 1  # nothing published, env not stepped
    _, rew, _, _, info = env.step({"d": np.array([2, 0, 0]), "c": np.zeros(6, np.float32)})
    assert len(published) == 4 and len(inner.received) == 2
    # the ledger saw only the accepted steps: A_1 = 2 is what step 0 forecast for step 1
    assert info["d"]["r_pred"] == 0.0 and info["d"]["forecast_hits"] == {2: True}


def test_pass_through_agent_with_nan_is_rejected_before_anything_is_published():
    published = []

    class Recorder:
        def publish(self, message):
            published.append(message)

    inner = ToyEnv(length=5)
    env = FoRLWrapper(inner, horizon=2, agents=["d"], channel=Recorder())
    env.reset()
    with pytest.raises(ValueError, match="agent 'c' contains NaN"):
        env.step({"d": np.array([0, 0]), "c": np.array([np.nan, 0.0], np.float32)})
    assert published == [] and inner.received == []


# ---------------------------------------------------------------- Dict observation layout


class ImageEnv(ToyEnv):
    """ToyEnv with a 36×36 RGB image observation (the smallest NatureCNN takes)."""

    def __init__(self, **kw):
        super().__init__(**kw)
        self._obs = {a: spaces.Box(0, 255, (36, 36, 3), np.uint8) for a in self.possible_agents}

    def _image(self):
        img = np.zeros((36, 36, 3), np.uint8)
        img[self.t % 36] = 255
        return img

    def reset(self, seed=None, options=None):
        _, infos = super().reset(seed, options)
        return {a: self._image() for a in self.agents}, infos

    def step(self, actions):
        _, rew, term, trunc, infos = super().step(actions)
        return {a: self._image() for a in self.possible_agents}, rew, term, trunc, infos


class SingleAgent(gym.Env):
    """One agent of a ParallelEnv as a gymnasium env (enough for SB3's DummyVecEnv)."""

    def __init__(self, env, agent):
        self.env, self.agent = env, agent
        self.observation_space, self.action_space = env.observation_space(agent), env.action_space(agent)

    def reset(self, seed=None, options=None):
        obs, infos = self.env.reset(seed=seed)
        return obs[self.agent], infos[self.agent]

    def step(self, action):
        obs, rew, term, trunc, infos = self.env.step({self.agent: action})
        return obs[self.agent], rew[self.agent], term[self.agent], trunc[self.agent], infos[self.agent]


def test_dict_layout_keeps_the_image_and_trains_with_multi_input_cnn():
    env = FoRLWrapper(ImageEnv(agents=("d",)), horizon=3, obs_layout="dict")
    space = env.observation_space("d")
    assert isinstance(space, spaces.Dict) and space["obs"] == env.unwrapped.observation_space("d")
    assert space["forecast_feedback"].shape == (2 * 3,)
    obs, _ = env.reset()
    assert obs["d"]["obs"].shape == (36, 36, 3) and not obs["d"]["forecast_feedback"].any()
    obs, *_ = env.step({"d": np.array([0, 2, 1])})
    np.testing.assert_array_equal(obs["d"]["forecast_feedback"], [0, 0, 1, 0, 1, 0])  # eq. 7, unflattened
    assert space.contains(obs["d"])
    flat, fb = env.split_observation("d", obs["d"])
    assert flat.shape == (36 * 36 * 3,) and fb.shape == (6,)
    venv = DummyVecEnv([lambda: SingleAgent(FoRLWrapper(ImageEnv(agents=("d",)), horizon=3, obs_layout="dict"), "d")])
    model = FoRLPPO("MultiInputPolicy", venv, horizon=3, lam=0.5, n_steps=16, batch_size=16, n_epochs=1, seed=0)
    assert type(model.policy.features_extractor.extractors["obs"]).__name__ == "NatureCNN"
    model.learn(32)
    assert "train/forecast_loss" in model.logger.name_to_value
