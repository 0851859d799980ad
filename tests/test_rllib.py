"""RLlib with FoRL: env creator + metrics callback, the LC term, action masks, the libsumo rule,
probing an RLlib checkpoint. Runs where the rllib extra is installed (``make test-ray``)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

pytest.importorskip("ray.rllib", reason='RLlib needs the rllib extra: pip install -e ".[rllib]" (make test-ray)')

import torch as th  # noqa: E402
from gymnasium import spaces  # noqa: E402

from forl_ma.envs.spec import EnvSpec  # noqa: E402
from forl_ma.forl.layout import ActionLayout  # noqa: E402
from forl_ma.forl.spec import ForecastSpec  # noqa: E402
from forl_ma.integrations.rllib import forl_ppo_config, make_rllib_env  # noqa: E402
from forl_ma.probes.metrics import internal_forecast  # noqa: E402
from forl_ma.runs.config import ConfigError  # noqa: E402
from forl_ma.testing.toy_envs import ClockEnv, ToyEnv  # noqa: E402

TINY = dict(train_batch_size_per_learner=120, minibatch_size=40, num_epochs=1)


@pytest.fixture(scope="module", autouse=True)
def local_ray():
    import ray

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, ignore_reinit_error=True)
    yield
    ray.shutdown()


def _toy_spec(horizon=3, kappa=0.5, **toy):
    return EnvSpec(ToyEnv, kwargs={"agents": ["d"], "length": 6, **toy}, forecast=ForecastSpec(horizon, kappa))


def _base_env(algo):
    """The library env inside the local env runner's (only) RLlib env."""
    return algo.env_runner.env.unwrapped.envs[0].unwrapped.par.unwrapped


def test_callback_reports_r_env_r_pred_and_if_of_the_library_infos():
    algo = forl_ppo_config(_toy_spec(), "rc", seed=0).training(**TINY).build_algo()
    try:
        episodes = algo.env_runner.sample(num_episodes=8, random_actions=True)
        logger = algo.env_runner.metrics
        metrics = {
            k: logger.peek(k)
            for k in ("forl/r_env", "forl/r_pred", *(f"forl/_IF_{h}_{s}" for h in (2, 3) for s in ("sum", "n")))
        }
    finally:
        algo.stop()
    actions = np.concatenate([np.asarray(e.get_actions()) for e in episodes])  # (N, L) augmented
    ids = np.concatenate([np.full(len(e), i) for i, e in enumerate(episodes)])
    assert all(e.is_done and len(e) == 6 for e in episodes)
    for h in (2, 3):  # the offline metric of the probes on the sampled announcements
        assert metrics[f"forl/_IF_{h}_sum"] / metrics[f"forl/_IF_{h}_n"] == pytest.approx(
            internal_forecast(actions, actions[:, 0], ids, h)
        )
    assert metrics["forl/r_env"] == pytest.approx(6.0)  # ToyEnv: reward 1 per step, r_pred not in it
    mismatches = sum(
        int(np.sum(np.asarray(e.get_actions())[: 6 - k, k] != np.asarray(e.get_actions())[k:, 0]))
        for e in episodes
        for k in (1, 2)
    )
    assert metrics["forl/r_pred"] == pytest.approx(-0.5 * mismatches / len(episodes))  # eq. 8, κ = 0.5


def test_if_rates_reach_the_training_result():
    algo = forl_ppo_config(_toy_spec(), "rc+lc", seed=0).training(**TINY).build_algo()
    try:
        result = algo.train()
    finally:
        algo.stop()
    runners = result["env_runners"]
    assert 0.0 <= runners["forl/IF_3"] <= runners["forl/IF_2"] <= 1.0
    assert math.isfinite(runners["forl/r_env"]) and runners["forl/r_pred"] <= 0.0
    learner = result["learners"]["default_policy"]
    assert math.isfinite(learner["forecast_loss"]) and learner["forecast_loss"] > 0


def test_lc_and_err_metrics_on_continuous_actions():
    spec = EnvSpec(ToyEnv, kwargs={"agents": ["c"], "length": 6}, forecast=ForecastSpec(3, 0.1))
    algo = forl_ppo_config(spec, "rc+lc", seed=0).training(**TINY).build_algo()
    try:
        result = algo.train()
    finally:
        algo.stop()
    assert result["env_runners"]["forl/ERR_3"] >= result["env_runners"]["forl/ERR_2"] > 0  # Σ‖Â − A‖₂ grows with h
    assert math.isfinite(result["learners"]["default_policy"]["forecast_loss"])


def test_lc_targets_are_the_executed_actions_of_later_steps_in_the_chunk():
    from forl_ma.integrations.rllib.lc import episode_targets

    layout = ActionLayout(spaces.Discrete(3), 3)
    actions = np.array([[0, 1, 1], [2, 0, 0], [1, 1, 2], [0, 0, 0], [0, 0, 0]])  # the last: PPO's bootstrap step
    targets, mask = episode_targets(actions, layout)
    assert targets.tolist() == [[2, 1], [1, 0], [0, 0], [0, 0], [0, 0]]
    assert mask.tolist() == [[True, True], [True, True], [True, False], [False, False], [False, False]]


def test_lc_loss_on_a_hand_checked_batch_and_its_gradient_reaches_the_forecast_heads():
    from forl_ma.agents.loss_conditioning import forecast_loss
    from forl_ma.integrations.rllib.lc import lc_distribution

    space = spaces.MultiDiscrete([3, 3, 3])
    layout = ActionLayout.from_augmented(space, 3)
    logits = th.zeros(2, 9, requires_grad=True)  # uniform heads: CE = log 3 for every target
    targets = th.tensor([[2, 1], [0, 0]])
    mask = th.tensor([[True, True], [True, False]])
    loss, per_k = forecast_loss(lc_distribution(logits, space), targets, mask, layout, beta=0.5)
    assert loss.item() == pytest.approx(math.log(3) * (1 + 0.5))  # Σ_k β^{k-1} mean CE
    assert per_k.tolist() == pytest.approx([math.log(3)] * 2)
    loss.backward()
    assert th.all(logits.grad[:, :3] == 0) and th.any(logits.grad[:, 3:] != 0)  # only forecast heads


def test_masked_env_trains_without_proposing_a_masked_action():
    spec = _toy_spec(action_mask=[1, 0, 1])
    env = make_rllib_env(spec)
    assert isinstance(env.observation_space, spaces.Dict)
    obs, _ = env.reset(seed=0)
    assert obs["action_mask"].tolist() == [1, 0, 1] + [1] * 6  # A_t masked, forecast slots free
    algo = forl_ppo_config(spec, "rc+lc", seed=0).training(**TINY).build_algo()
    try:
        algo.train()
        received = [a["d"] for a in _base_env(algo).received]
    finally:
        algo.stop()
    assert len(received) >= 120 and 1 not in received


def test_multi_agent_env_shares_one_policy():
    spec = EnvSpec(ClockEnv, kwargs={"n_agents": 2, "T": 10}, forecast=ForecastSpec(3, 0.1))
    algo = forl_ppo_config(spec, "rc+lc", seed=0).training(**TINY).build_algo()
    try:
        result = algo.train()
    finally:
        algo.stop()
    assert "forl/IF_3" in result["env_runners"] and "forecast_loss" in result["learners"]["shared"]


def test_libsumo_with_two_simulations_per_process_is_a_config_error():
    spec = EnvSpec("intersection_v0", forecast=ForecastSpec(3, 0.1))
    with pytest.raises(ConfigError, match=r"num_envs_per_env_runner=1.*backend='traci'"):
        forl_ppo_config(spec, "rc", num_env_runners=1, num_envs_per_env_runner=2).build_algo()
    local_eval = forl_ppo_config(spec, "rc", num_env_runners=0).evaluation(evaluation_interval=1)
    with pytest.raises(ConfigError, match="libsumo runs one SUMO simulation per process"):
        local_eval.build_algo()
    from forl_ma.integrations.rllib import check_one_simulation_per_process

    traci = forl_ppo_config(spec.replace(kwargs={"backend": "traci"}), "rc", num_envs_per_env_runner=2)
    check_one_simulation_per_process(traci)  # TraCI: SUMO in child processes, any layout


def test_method_must_agree_with_the_spec():
    with pytest.raises(ConfigError, match="'rc' trains with λ = 0"):
        forl_ppo_config(_toy_spec(), "rc", lam=0.5)
    with pytest.raises(ConfigError, match="'lc' trains with κ = 0"):
        forl_ppo_config(_toy_spec(kappa=0.1), "lc")


def test_probe_loads_an_rllib_checkpoint_and_acts_deterministically(tmp_path):
    from forl_ma.integrations.rllib import save_checkpoint
    from forl_ma.probes.loading import load_target
    from forl_ma.runs.checkpoint import UntrustedPickleError

    spec = _toy_spec(action_mask=[1, 0, 1])
    algo = forl_ppo_config(spec, "rc+lc", seed=0).training(**TINY).build_algo()
    try:
        algo.train()
        path = save_checkpoint(algo, tmp_path / "ckpt")
    finally:
        algo.stop()
    with pytest.raises(UntrustedPickleError, match="--trust-pickle"):
        load_target(str(path))
    target = load_target(str(path), trust_pickle=True)
    obs, infos = target.env.reset(seed=0)
    policy = target.policies["d"]
    batch = np.stack([obs["d"]] * 4)
    out = policy.act(batch, [infos["d"]] * 4)
    assert out.actions.shape == (4, 3) and (out.actions == out.actions[0]).all()
    assert out.probs.shape == (4, 3, 3) and out.probs[:, 0, 1].max() < 1e-6  # masked A_t never chosen
    assert out.hidden is not None and out.hidden.shape[0] == 4
    target.env.step({"d": out.actions[0]})
    from forl_ma.runs.evaluation import evaluate_policy

    ev = evaluate_policy(target.policies, spec, episodes=2)  # the library's evaluation of the RLlib policy
    assert ev["r_env_mean"] == 6.0 and set(ev["IF"]) == {2, 3}
    from forl_ma.cli import main

    out = tmp_path / "probe"
    args = ["--horizons", "2", "--train", "120", "--val", "60", "--test", "60", "--epochs", "1", "--no-progress"]
    assert main(["probe", str(path), "--trust-pickle", *args, "--no-wmu", "--no-q", "--out", str(out)]) == 0
    (row,) = json.loads((out / "probe_report.json").read_text())["rows"]
    assert row["agent"] == "d" and row["IF"]["2"] is not None and row["SAP"]["2"] is not None


def test_rllib_trains_on_a_sumo_env_with_one_runner_and_masks():
    spec = EnvSpec(
        "intersection_v0", kwargs={"episode_seconds": 90, "min_green": 6}, forecast=ForecastSpec(3, 0.1)
    )  # min_green: masked actions (the env rejects them)
    config = forl_ppo_config(spec, "rc+lc", num_env_runners=1, seed=0)
    algo = config.training(train_batch_size_per_learner=60, minibatch_size=30, num_epochs=1).build_algo()
    try:
        result = algo.train()
    finally:
        algo.stop()
    runners = result["env_runners"]
    assert runners["num_episodes"] >= 1 and "forl/IF_3" in runners
    assert runners["forl/episode/vehicles"] > 0
