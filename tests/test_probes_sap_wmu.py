"""SAP / SAP_IS / WMU against agents of known forecastability.

These use a small Transformer (the paper's architecture with fewer/narrower layers) so the
suite stays fast on two CPU cores; the end-to-end test runs the paper configuration."""

import math

import numpy as np
import pytest
import torch
from test_probes_dataset import _forl_cycle_policy

from forl_ma.probes.dataset import ActionSpec, AgentTrajectories
from forl_ma.probes.recording import record_dataset
from forl_ma.probes.report import ProbeConfig, format_table, probe_dataset
from forl_ma.probes.sap import SAP
from forl_ma.probes.transformer import TransformerConfig
from forl_ma.probes.wmu import WMU, wmu_supported
from forl_ma.testing.scripted_policies import cycle_policy, iid_policy
from forl_ma.testing.toy_envs import ClockEnv

torch.set_num_threads(1)

SMALL = TransformerConfig(emb_dim=32, nhead=4, num_layers=1, dim_feedforward=64, max_epochs=12, patience=3, seed=0)
SPEC4 = ActionSpec("discrete", n=4)


@pytest.fixture(scope="module")
def cycle_ds():
    return record_dataset(ClockEnv(T=30), {"agent_0": cycle_policy()}, 1500, 300, 300, seed=0, progress=False)


def test_sap_and_wmu_forecast_a_fixed_cycle(cycle_ds):
    tr, va, te = (cycle_ds.get(s, "agent_0") for s in ("train", "val", "test"))
    sap = SAP(SPEC4, (2, 5), cfg=SMALL)
    sap.fit(tr, va)
    res = sap.evaluate(te)
    assert res[2] >= 0.97 and res[5] >= 0.97, res
    wmu = WMU(SPEC4, (2, 5), cfg=SMALL)
    wmu.fit(tr, va)
    res = wmu.evaluate(te, cycle_policy())
    assert res[2] >= 0.97 and res[5] >= 0.95, res


def _iid_data(n_actions, N, seed, T=50):
    rng = np.random.default_rng(seed)
    return AgentTrajectories(
        obs=rng.standard_normal((N, 3)).astype(np.float32),
        actions=rng.integers(n_actions, size=N),
        episode=np.arange(N) // T,
        t=np.arange(N) % T,
    )


def test_sap_on_iid_uniform_actions_is_chance():
    n, N = 2, 3000
    tr, va, te = _iid_data(n, 1000, 0), _iid_data(n, 300, 1), _iid_data(n, N, 2)
    cfg = TransformerConfig(**{**SMALL.__dict__, "max_epochs": 2})
    sap = SAP(ActionSpec("discrete", n=n), (1, 2, 3), cfg=cfg)
    sap.fit(tr, va)
    res = sap.evaluate(te)
    for h in (1, 2, 3):
        # future iid actions are independent of everything SAP sees: any predictor scores
        # (1/n)^h in expectation; tolerance 4 binomial standard deviations
        p = (1 / n) ** h
        m = N - (N // 50) * (h - 1)
        assert abs(res[h] - p) <= 4 * math.sqrt(p * (1 - p) / m), (h, res[h])


def test_sap_is_uses_hidden_activations():
    # actions iid, but the "hidden layer" encodes A_t and A_{t+1}: SAP_IS(2) ≈ 1, SAP(2) ≈ 1/16
    def data(N, seed):
        d = _iid_data(4, N, seed)
        nxt = np.roll(d.actions, -1)
        hid = np.concatenate([np.eye(4)[d.actions], np.eye(4)[nxt]], axis=1).astype(np.float32)
        return AgentTrajectories(obs=d.obs, actions=d.actions, episode=d.episode, t=d.t, hidden=hid)

    tr, va, te = data(1500, 0), data(300, 1), data(600, 2)
    sap_is = SAP(SPEC4, (2,), use_hidden=True, cfg=SMALL)
    sap_is.fit(tr, va)
    assert sap_is.evaluate(te)[2] >= 0.95
    assert sap_is.name == "SAP_IS"


def test_sap_bad_inputs():
    d = _iid_data(4, 100, 0, T=5)
    with pytest.raises(ValueError, match="longer than every episode"):
        SAP(SPEC4, (2, 10), cfg=SMALL).fit(d, d)
    with pytest.raises(ValueError, match="hidden activations"):
        SAP(SPEC4, (2,), use_hidden=True, cfg=SMALL).fit(d, d)
    empty = d.subset(np.arange(0))
    with pytest.raises(ValueError, match="empty"):
        SAP(SPEC4, (2,), cfg=SMALL).fit(empty, d)
    with pytest.raises(ValueError, match="horizons must be positive"):
        SAP(SPEC4, (0,))
    sap = SAP(SPEC4, (2,), cfg=TransformerConfig(**{**SMALL.__dict__, "max_epochs": 1}))
    with pytest.raises(RuntimeError, match="before fit"):
        sap.predict(d)
    sap.fit(d, d)
    other = AgentTrajectories(
        obs=np.zeros((20, 5), np.float32), actions=np.zeros(20, int), episode=np.zeros(20, int), t=np.arange(20)
    )
    with pytest.raises(ValueError, match="observation dimension 5 does not match"):
        sap.evaluate(other)
    with pytest.raises(ValueError, match="exceeds the trained horizon"):
        sap.evaluate(d, horizons=(3,))


def test_wmu_skips_policies_that_are_not_functions_of_the_observation():
    ok, why = wmu_supported(iid_policy(4))
    assert not ok and "not a function of the observation" in why
    assert wmu_supported(None) == (False, "no policy callable on observations was given")
    ds = record_dataset(ClockEnv(T=20), {"agent_0": iid_policy(4)}, 200, 60, 60, progress=False)
    cfg = ProbeConfig(horizons=(2,), model=TransformerConfig(**{**SMALL.__dict__, "max_epochs": 1}))
    rep = probe_dataset(ds, {"agent_0": iid_policy(4)}, cfg)
    row = rep["rows"][0]
    assert row["WMU"] == {2: None} and "not a function" in row["skipped"]["WMU"]
    assert row["Q"] is None and "Q" in row["skipped"]
    assert "WMU skipped" in format_table(rep)


def test_wmu_for_forl_policy_builds_feedback_from_imagined_forecasts():
    from forl_ma.forl import FoRLWrapper

    L = 3
    env = FoRLWrapper(ClockEnv(T=30), horizon=L)
    pol = _forl_cycle_policy(L)
    ds = record_dataset(env, {"agent_0": pol}, 1500, 300, 300, progress=False)
    forl = ds.meta["forl"]
    assert forl["horizon"] == L and forl["feedback"] is True
    wmu = WMU(SPEC4, (2, 5), cfg=SMALL, forl=forl)
    tr, va, te = (ds.get(s, "agent_0") for s in ("train", "val", "test"))
    wmu.fit(tr, va)
    wmu.check_feedback(te)  # rebuilt feedback equals the wrapper's
    res = wmu.evaluate(te, pol)
    assert res[2] >= 0.97 and res[5] >= 0.95, res
    # a wrong feedback width is caught before unrolling
    broken = WMU(SPEC4, (2,), cfg=SMALL, forl={"horizon": 4, "feedback": True})
    with pytest.raises(ValueError, match="feedback encoding does not match"):
        broken.check_feedback(te)


def _linear_system(N, seed, T=40):
    """s_{t+1} = R s_t + 0.5 a_t (R a rotation), a_t = K s_t (continuous, markov policy)."""
    rng = np.random.default_rng(seed)
    th = 0.3
    R = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    K = np.array([[0.2, -0.1]])
    obs, act = [], []
    for _ in range(N // T):
        s = rng.standard_normal(2)
        for _ in range(T):
            a = K @ s
            obs.append(s.copy())
            act.append(a)
            s = R @ s + 0.5 * np.array([a[0], 0.0])
    n = len(obs)
    return AgentTrajectories(
        obs=np.asarray(obs, np.float32),
        actions=np.asarray(act, np.float32),
        episode=np.arange(n) // T,
        t=np.arange(n) % T,
    ), K


def test_continuous_actions_sap_and_wmu_err_seq():
    tr, K = _linear_system(1600, 0)
    va, _ = _linear_system(400, 1)
    te, _ = _linear_system(400, 2)
    spec = ActionSpec("continuous", dim=1, low=(-5.0,), high=(5.0,))
    from forl_ma.probes.metrics import err_seq, future_windows, valid_starts
    from forl_ma.probes.policies import CallablePolicy

    pol = CallablePolicy(lambda o: o @ K.T, probs_fn=lambda o: o @ K.T, batched=True, continuous=True)
    st = valid_starts(te.episode, 3)
    const = err_seq(np.zeros((len(st), 3, 1)), future_windows(te.actions, st, 3))  # predict 0 always
    sap = SAP(spec, (1, 3), cfg=SMALL)
    sap.fit(tr, va)
    res = sap.evaluate(te)
    assert res[3] < 0.35 * const, (res, const)
    wmu = WMU(spec, (1, 3), cfg=SMALL)
    wmu.fit(tr, va)
    res_w = wmu.evaluate(te, pol)
    assert res_w[1] < 1e-5  # A_t is the policy on the real S_t
    assert res_w[3] < 0.35 * const, (res_w, const)


def test_report_multi_agent_rows_and_horizon_errors(tmp_path):
    from forl_ma.probes.report import write_report

    env = ClockEnv(n_agents=2, T=8)
    pol = cycle_policy()
    ds = record_dataset(env, {a: pol for a in env.possible_agents}, 160, 48, 48, progress=False)
    cfg = ProbeConfig(horizons=(2, 3), model=TransformerConfig(**{**SMALL.__dict__, "max_epochs": 1}), q=False)
    rep = probe_dataset(ds, {a: pol for a in env.possible_agents}, cfg, label="clock")
    assert [r["label"] for r in rep["rows"]] == ["clock/agent_0", "clock/agent_1"]
    js, cs = write_report(rep, tmp_path / "r.json")
    assert len(cs.read_text().strip().splitlines()) == 1 + 2 * 2  # header + (agent, h) rows
    with pytest.raises(ValueError, match="longer than every episode"):
        probe_dataset(ds, {}, ProbeConfig(horizons=(2, 9), model=cfg.model))
