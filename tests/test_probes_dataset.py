"""Recording (plain and FoRL agents), dataset save/load, history windows, bad inputs."""

import json

import numpy as np
import pytest

from forl_ma.probes import internal_forecast
from forl_ma.probes.dataset import AgentTrajectories, history_index, load_dataset, save_dataset
from forl_ma.probes.policies import CallablePolicy
from forl_ma.probes.recording import record_dataset, record_split
from forl_ma.testing.scripted_policies import CYCLE, cycle_from_obs, cycle_policy, iid_policy
from forl_ma.testing.toy_envs import ClockEnv


def test_record_split_exact_size_episodes_and_time_index():
    env = ClockEnv(T=7)
    data = record_split(env, {"agent_0": cycle_policy()}, 30, seed=3, progress=False)["agent_0"]
    assert len(data) == 30
    assert data.episode.tolist() == sorted(data.episode.tolist())
    assert data.n_episodes == 5  # 4 full episodes of 7 + a cut one of 2
    for e in np.unique(data.episode):
        t = data.t[data.episode == e]
        assert t.tolist() == list(range(len(t)))
    assert data.obs.shape == (30, 3) and data.obs.dtype == np.float32
    assert data.actions.dtype == np.int64
    assert np.array_equal(data.actions, cycle_from_obs(data.obs))
    assert data.forecasts is None and data.policy_obs is None


def test_record_multi_agent_parameter_sharing_batches_agents():
    calls = []

    def fn(o):
        calls.append(len(o))
        return cycle_from_obs(o)

    pol = CallablePolicy(fn, batched=True)
    env = ClockEnv(n_agents=3, T=5)
    out = record_split(env, {a: pol for a in env.possible_agents}, 10, progress=False)
    assert set(out) == set(env.possible_agents)
    assert all(len(v) == 10 for v in out.values())
    assert set(calls) == {3}  # one batched call per step for the three agents


def test_record_missing_policy_and_bad_size():
    env = ClockEnv(n_agents=2)
    with pytest.raises(KeyError, match="no policy for agents"):
        record_split(env, {"agent_0": cycle_policy()}, 5, progress=False)
    with pytest.raises(ValueError, match="n_steps must be > 0"):
        record_split(env, {a: cycle_policy() for a in env.possible_agents}, 0, progress=False)


def test_record_dataset_splits_are_disjoint_and_roundtrip(tmp_path):
    env = ClockEnv(T=20)
    ds = record_dataset(env, {"agent_0": iid_policy(4)}, 60, 40, 40, seed=1, progress=False)
    assert {k: len(v["agent_0"]) for k, v in ds.splits.items()} == {"train": 60, "val": 40, "test": 40}
    # different reset seeds per split: the noise observations differ
    assert not np.allclose(ds.splits["train"]["agent_0"].obs[:40], ds.splits["val"]["agent_0"].obs)
    folder = save_dataset(ds, tmp_path / "ds")
    assert sorted(p.name for p in folder.iterdir()) == ["manifest.json", "test.npz", "train.npz", "val.npz"]
    man = json.loads((folder / "manifest.json").read_text())
    assert man["agents"] == ["agent_0"]
    assert man["action_specs"]["agent_0"] == {"kind": "discrete", "n": 4, "dim": 0, "low": [], "high": []}
    assert man["meta"]["sizes"] == {"train": 60, "val": 40, "test": 40}
    back = load_dataset(folder)
    for split in ("train", "val", "test"):
        a, b = ds.get(split, "agent_0").arrays(), back.get(split, "agent_0").arrays()
        assert a.keys() == b.keys()
        for k in a:
            assert np.array_equal(a[k], b[k]), (split, k)
    with pytest.raises(FileNotFoundError, match="manifest"):
        load_dataset(tmp_path)


def test_trajectories_validate_lengths_and_order():
    with pytest.raises(ValueError, match="'actions' has 2 steps but obs has 3"):
        AgentTrajectories(obs=np.zeros((3, 2)), actions=np.zeros(2, int), episode=np.zeros(3, int), t=np.arange(3))
    with pytest.raises(ValueError, match="non-decreasing"):
        AgentTrajectories(obs=np.zeros((3, 2)), actions=np.zeros(3, int), episode=np.array([1, 0, 0]), t=np.arange(3))


def test_history_index_pads_before_episode_start():
    ep = np.array([0, 0, 0, 1, 1])
    h = history_index(ep, np.array([0, 2, 3, 4]), 3)
    assert h.tolist() == [[-1, -1, 0], [0, 1, 2], [-1, -1, 3], [-1, 3, 4]]


def _forl_cycle_policy(L, wrong_last=False, n=4):
    """Reads the clock from the env part of the FoRL observation; announces the true cycle
    (or a wrong last slot); probabilities one-hot on the announced actions."""

    def announce(o):
        a0 = cycle_from_obs(o[:, :2])
        full = np.stack([(a0 + k) % n for k in range(L)], axis=1)
        if wrong_last:
            full[:, -1] = (full[:, -1] + 1) % n
        return full

    def probs(o):
        f = announce(o)
        p = np.zeros(f.shape + (n,))
        np.put_along_axis(p, f[..., None], 1.0, axis=-1)
        return p

    return CallablePolicy(announce, probs_fn=probs, batched=True)


def test_record_forl_agent_announcements_feedback_and_if():
    from forl_ma.forl import FoRLWrapper
    from forl_ma.forl.layout import ActionLayout

    L = 3
    env = FoRLWrapper(ClockEnv(T=12), horizon=L, kappa=0.1)
    data = record_split(env, {"agent_0": _forl_cycle_policy(L)}, 50, progress=False)["agent_0"]
    assert data.obs.shape == (50, 3)  # env observation without the feedback
    assert data.policy_obs.shape == (50, 3 + (L - 1) * 4)
    assert data.forecasts.shape == (50, L) and data.forecasts.dtype == np.int64
    assert np.array_equal(data.actions, data.forecasts[:, 0])
    assert np.allclose(data.forecast_probs, 1.0)
    assert data.probs.shape == (50, 4)
    layout = ActionLayout(ClockEnv().action_space("agent_0"), L)
    for i in range(1, 50):
        fb = layout.encode_feedback(data.forecasts[i - 1, 1:] if data.t[i] > 0 else None)
        assert np.array_equal(data.policy_obs[i, 3:], fb)
    for h in (1, 2, 3):
        assert internal_forecast(data.forecasts, data.actions, data.episode, h) == pytest.approx(1.0)
    bad = record_split(env, {"agent_0": _forl_cycle_policy(L, wrong_last=True)}, 50, progress=False)["agent_0"]
    assert internal_forecast(bad.forecasts, bad.actions, bad.episode, 2) == pytest.approx(1.0)
    assert internal_forecast(bad.forecasts, bad.actions, bad.episode, 3) == pytest.approx(0.0)
    assert CYCLE == [0, 1, 2, 3]


def test_record_continuous_forl_agent_executed_action_is_the_first_element():
    """A FoRL agent with Box actions (highway continuous): each record's action is A_t, the
    first of its L announced elements (the recording reshaped (L·d,) twice and failed)."""
    from forl_ma.forl import FoRLWrapper
    from forl_ma.testing.toy_envs import ToyEnv

    L = 3
    env = FoRLWrapper(ToyEnv(length=5, agents=("c",)), horizon=L, kappa=0.1)
    rng = np.random.default_rng(0)
    policy = CallablePolicy(lambda o: rng.uniform(-1, 1, (len(o), L * 2)), batched=True, continuous=True)
    data = record_split(env, {"c": policy}, 20, progress=False)["c"]
    assert data.forecasts.shape == (20, L, 2) and data.actions.shape == (20, 2)
    assert np.array_equal(data.actions, data.forecasts[:, 0])
    assert not np.array_equal(data.forecasts[:, 0], data.forecasts[:, 1])  # the slots are not mixed up
