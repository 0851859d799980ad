"""The paper's baselines (forl_ma.baselines): TERL's shaped reward, ExFoRL's forecasts and their
feedback, open-loop chunking, and each method trained and evaluated from the command line."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from pettingzoo import ParallelEnv

from forl_ma.agents.forl_ppo import FoRLPPO
from forl_ma.agents.loss_conditioning import forecast_loss
from forl_ma.agents.vec_env import ParallelVecEnv
from forl_ma.baselines.chunking import OpenLoopChunkWrapper
from forl_ma.baselines.exforl import ExFoRLPolicy
from forl_ma.baselines.spec import TERLSpec
from forl_ma.baselines.terl import TERLRewardVecEnv, terl_reward
from forl_ma.cli import main as cli_main
from forl_ma.envs.spec import EnvSpec, build_env
from forl_ma.forl import ForecastStats, FoRLWrapper
from forl_ma.runs.config import ConfigError, RunConfig
from forl_ma.testing.toy_envs import ToyEnv


# ---------------------------------------------------------------------- TERL
def _toy_discrete():
    return ToyEnv(length=4, agents=("d",))


def _fixed_predictor(vec: TERLRewardVecEnv, probs) -> None:
    """Make q output ``probs`` whatever its input (zero last-layer weights, log-prob bias)."""
    last = vec.predictor.net[-1]
    with th.no_grad():
        last.weight.zero_()
        last.bias.copy_(th.log(th.tensor(probs, dtype=th.float32)))


def test_terl_shaped_reward_hand_computed():
    vec = TERLRewardVecEnv(ParallelVecEnv([_toy_discrete]), TERLSpec(alpha=0.1, predictor_every=10_000))
    _fixed_predictor(vec, [0.5, 0.25, 0.25])
    vec.reset()
    _, rewards, _, infos = vec.step(np.array([1]))
    # r* = r_env + α·log q(a_t | …) = 1 + 0.1·log 0.25
    assert rewards[0] == pytest.approx(1.0 + 0.1 * math.log(0.25), abs=1e-6)
    assert infos[0]["r_env"] == 1.0
    assert infos[0]["r_pred"] == pytest.approx(0.1 * math.log(0.25), abs=1e-6)
    _, rewards, _, _ = vec.step(np.array([0]))
    assert rewards[0] == pytest.approx(1.0 + 0.1 * math.log(0.5), abs=1e-6)
    assert terl_reward(np.array([2.0]), np.array([-1.5]), 0.2)[0] == pytest.approx(1.7)
    vec.close()


def test_terl_predictor_learns_the_policys_actions_online():
    spec = TERLSpec(alpha=0.1, predictor_every=8, predictor_epochs=20, predictor_lr=1e-2, predictor_batch=8)
    vec = TERLRewardVecEnv(ParallelVecEnv([_toy_discrete]), spec, seed=0)
    vec.reset()
    first = None
    for _ in range(16):  # always action 2: q must learn it; updates after steps 8 and 16
        _, rewards, _, infos = vec.step(np.array([2]))
        first = infos[0]["r_pred"] if first is None else first
    assert vec.last_loss is not None
    _, _, _, infos = vec.step(np.array([2]))
    assert infos[0]["r_pred"] > first  # log q(2 | …) rose from about log(1/3)
    assert infos[0]["r_pred"] > 0.1 * math.log(0.9)
    vec.close()


def test_terl_config_and_errors():
    cfg = RunConfig.for_method("terl", EnvSpec(), terl={"alpha": 0.3})
    assert cfg.terl == TERLSpec(alpha=0.3) and cfg.forecast is None and not cfg.forl
    assert RunConfig.from_dict(cfg.to_dict()) == cfg
    assert "terl" not in RunConfig.for_method("ppo", EnvSpec()).to_dict()  # other configs read as before
    with pytest.raises(ConfigError, match="terl"):
        RunConfig.for_method("ppo", EnvSpec(), terl={"alpha": 0.3})
    with pytest.raises(ValueError, match="alpha"):
        TERLSpec(alpha=-1.0)


# ---------------------------------------------------------------------- ExFoRL
def _exforl_model(horizon=3):
    venv = ParallelVecEnv([lambda: FoRLWrapper(ToyEnv(length=6, agents=("d",)), horizon=horizon, kappa=0.5)])
    return FoRLPPO(ExFoRLPolicy, venv, lam=1.0, n_steps=16, batch_size=16, n_epochs=1, seed=0), venv


def _fix_logits(layer, bias) -> None:
    with th.no_grad():
        layer.weight.zero_()
        layer.bias.copy_(th.tensor(bias, dtype=th.float32))


def test_exforl_forecasts_feedback_and_if_hand_computed():
    model, venv = _exforl_model(horizon=3)
    policy = model.policy
    _fix_logits(policy.action_net, [0.0, 0.0, 9.0])  # the policy executes 2
    _fix_logits(policy.forecaster[-1], [0.0, 0.0, 9.0, 9.0, 0.0, 0.0])  # forecasts: t+1 → 2, t+2 → 0
    env = FoRLWrapper(ToyEnv(length=6, agents=("d",)), horizon=3, kappa=0.5)
    obs, _ = env.reset(seed=0)
    stats = ForecastStats()
    for t in range(6):
        action, _ = model.predict(obs["d"][None], deterministic=True)
        assert action[0].tolist() == [2, 2, 0]
        obs, rewards, _, _, infos = env.step({"d": action[0]})
        stats.add_info(infos["d"])
        # eq. 7: the next observation ends with one-hot(2) ⊕ one-hot(0)
        assert obs["d"][2:].tolist() == [0, 0, 1, 1, 0, 0]
        # eq. 8 with κ = 0.5: the 2-step forecast (0) made at t−2 misses A_t = 2
        assert infos["d"]["r_pred"] == (-0.5 if t >= 2 else 0.0)
    assert stats.rates() == {2: 1.0, 3: 0.0}  # (2, 2) always kept; (2, 2, 0) never
    venv.close()


def test_exforl_rl_loss_and_forecast_loss_train_separate_networks():
    model, venv = _exforl_model(horizon=3)
    policy = model.policy
    obs = th.zeros((4, *policy.observation_space.shape))
    actions = th.tensor([[0, 1, 2], [1, 1, 1], [2, 0, 1], [0, 0, 0]])
    _, log_prob, entropy, dist = policy.evaluate_with_distribution(obs, actions)
    (log_prob.sum() + entropy.sum()).backward(retain_graph=True)
    assert all(p.grad is None or not p.grad.any() for p in policy.forecaster.parameters())
    assert policy.action_net.weight.grad is not None
    policy.zero_grad()
    lc, _ = forecast_loss(dist, actions[:, 1:], th.ones((4, 2), dtype=th.bool), model.layout, 1.0)
    lc.backward()
    assert policy.forecaster[-1].weight.grad.abs().sum() > 0
    assert policy.action_net.weight.grad is None or not policy.action_net.weight.grad.any()
    venv.close()


def test_exforl_continuous_forecasts_are_the_forecasters_means():
    venv = ParallelVecEnv([lambda: FoRLWrapper(ToyEnv(length=6, agents=("c",)), horizon=3, kappa=0.5)])
    model = FoRLPPO(
        ExFoRLPolicy, venv, lam=1.0, n_steps=16, batch_size=16, n_epochs=1, seed=0, policy_kwargs={"horizon": 3}
    )
    _fix_logits(model.policy.forecaster[-1], [0.5, -0.5, 0.25, 0.0])  # Â_{t+1} = (0.5, −0.5), Â_{t+2} = (0.25, 0)
    obs = np.zeros((4, *model.observation_space.shape), np.float32)
    sampled, _ = model.predict(obs, deterministic=False)
    assert sampled.shape == (4, 6)
    assert np.allclose(sampled[:, 2:], [0.5, -0.5, 0.25, 0.0])  # forecasts are not sampled
    assert len(set(np.round(sampled[:, 0], 6))) > 1  # A_t is
    model.learn(32)
    venv.close()


def test_exforl_and_fao_configs():
    ex = RunConfig.for_method("exforl", EnvSpec(), forecast={"horizon": 4, "kappa": 0.2})
    assert ex.forl and ex.forecast.feedback and ex.loss.lam > 0
    fao = RunConfig.for_method("fao", EnvSpec(), forecast={"horizon": 4})
    assert fao.forl and fao.forecast.feedback is False
    with pytest.raises(ConfigError, match="feedback"):
        RunConfig.for_method("fao", EnvSpec(), forecast={"feedback": True})
    with pytest.raises(ConfigError, match="exforl"):
        RunConfig.for_method("exforl", EnvSpec(), loss={"lam": 0.0})


# ---------------------------------------------------------------------- chunking
class _Poison:
    """An observation that fails when anything reads it."""

    def _fail(self, *args, **kwargs):
        raise AssertionError("a mid-chunk observation was read")

    __array__ = __getitem__ = __float__ = __len__ = __iter__ = __eq__ = _fail
    __hash__ = object.__hash__


class _PoisonEnv(ParallelEnv):
    """Observation [t] at steps that are multiples of ``every``, a poisoned object otherwise."""

    metadata = {"name": "poison_v0", "render_modes": [], "is_parallelizable": True}

    def __init__(self, every: int, length: int):
        self.every, self.length, self.render_mode = every, length, None
        self.possible_agents, self.agents = ["a"], []
        self.received: list[int] = []

    def observation_space(self, agent):
        return spaces.Box(0, 100, (1,), np.float32)

    def action_space(self, agent):
        return spaces.Discrete(4)

    def reset(self, seed=None, options=None):
        self.t, self.agents = 0, ["a"]
        return {"a": np.array([0.0], np.float32)}, {"a": {}}

    def step(self, actions):
        self.received.append(int(actions["a"]))
        self.t += 1
        done = self.t >= self.length
        obs = np.array([self.t], np.float32) if self.t % self.every == 0 or done else _Poison()
        if done:
            self.agents = []
        return {"a": obs}, {"a": float(self.t)}, {"a": False}, {"a": done}, {"a": {"t": self.t}}


def test_chunking_executes_the_chunk_without_reading_mid_chunk_observations():
    inner = _PoisonEnv(every=3, length=7)
    env = OpenLoopChunkWrapper(inner, chunk=3)
    assert env.action_space("a") == spaces.MultiDiscrete([4, 4, 4])
    obs, _ = env.reset()
    seen = [obs["a"].tolist()]
    chunks = [np.array([1, 2, 3]), np.array([0, 0, 1]), np.array([3, 2, 1])]
    results = []
    for chunk in chunks:
        obs, rewards, _, truncs, infos = env.step({"a": chunk})
        seen.append(np.asarray(obs["a"]).tolist())
        results.append((rewards["a"], infos["a"]["chunk_steps"], truncs["a"]))
        if not env.agents:
            break
    assert inner.received == [1, 2, 3, 0, 0, 1, 3]  # every element in order, the last chunk cut at the end
    assert seen == [[0.0], [3.0], [6.0], [7.0]]  # the policy saw chunk ends only
    assert results == [(1 + 2 + 3, 3, False), (4 + 5 + 6, 3, False), (7, 1, True)]


def test_chunking_through_the_env_spec():
    env = build_env(EnvSpec(env=lambda: ToyEnv(length=5, agents=("d", "c")), chunk=2))
    assert isinstance(env, OpenLoopChunkWrapper)
    assert env.action_space("c").shape == (4,)
    with pytest.raises(ValueError, match="exclude"):
        EnvSpec(chunk=2, forecast=RunConfig().forecast)
    cfg = RunConfig.for_method("chunking", EnvSpec(), forecast={"horizon": 4})
    assert cfg.env.chunk == 4 and cfg.forecast is None and cfg.loss is None
    with pytest.raises(ConfigError, match="chunk"):
        RunConfig.for_method("chunking", EnvSpec(), forecast={"kappa": 0.1})


# ---------------------------------------------------------------------- the CLI, end to end
TINY_ALGO = '{"n_steps": 256, "batch_size": 128, "n_epochs": 1}'
METHOD_FLAGS = {
    "terl": ["--alpha", "0.05", "--predictor-every", "256"],
    "exforl": ["-L", "3", "--kappa", "0.1"],
    "chunking": ["-L", "3"],
    "fao": ["-L", "3"],
}


def _train_and_evaluate(tmp_path, method, env_flags, episodes, steps=512, algo=TINY_ALGO):
    out = tmp_path / method
    argv = ["train", "--method", method, *METHOD_FLAGS[method], "--timesteps", str(steps), "--n-envs", "2"]
    argv += [*env_flags, "--algo-kwargs", algo, "--out", str(out)]
    assert cli_main(argv) == 0
    assert cli_main(["evaluate", str(out), "--episodes", str(episodes)]) == 0
    result = json.loads((out / "eval.json").read_text())
    rows = json.loads((out / "metrics.json").read_text())
    return result, rows


@pytest.mark.parametrize("method", sorted(METHOD_FLAGS))
def test_each_baseline_trains_and_evaluates_from_the_cli_on_lunarlander(tmp_path, method):
    result, rows = _train_and_evaluate(tmp_path, method, [], episodes=1)
    assert math.isfinite(result["r_env_mean"]) and rows[-1]["timesteps"] >= 512
    if method in ("exforl", "fao"):
        assert set(result["IF"]) == {"2", "3"}
    if method == "terl":
        assert "ep_r_pred" in rows[-1] and rows[-1]["ep_r_pred"] < 0  # α·log q ≤ α·0 for a categorical q


@pytest.mark.slow
def test_each_baseline_trains_and_evaluates_from_the_cli_on_intersection(tmp_path):
    env_flags = ["--env", "intersection_v0", "--env-kwargs", '{"episode_seconds": 150}']
    algo = '{"n_steps": 64, "batch_size": 64, "n_epochs": 1}'
    for method in sorted(METHOD_FLAGS):
        result, _ = _train_and_evaluate(tmp_path, method, env_flags, episodes=1, steps=128, algo=algo)
        assert result["r_env_mean"] < 0  # waiting vehicles cost reward
        if method == "chunking":  # a chunk of 3 decisions: 50 decisions → 17 chunks
            assert result["episode_length_mean"] == 17


# ---------------------------------------------------------------------- perturbation (Table 4a)
class _Watch:
    """Step listener (after the perturbation's): the stop-line distance of each vehicle moved
    this second and of each vehicle that departed normally, and SUMO's collisions."""

    def __init__(self):
        self.at_move, self.after_move, self.normal, self.collisions, self._n = {}, {}, [], 0, 0

    def __call__(self, env):
        conn, p = env.conn, env.perturbation
        distance = lambda vid: (conn.vehicle.getNextTLS(vid) or [(None, None, -1.0)])[0][2]  # noqa: E731
        for vid in self.at_move:
            if vid not in self.after_move and vid in conn.vehicle.getIDList():
                self.after_move[vid] = distance(vid)
        moved = [] if p is None else p.moved
        for vid, _, _ in moved[self._n :]:
            self.at_move[vid] = distance(vid)
        self._n = len(moved)
        chosen = set() if p is None else {v for v in conn.simulation.getDepartedIDList() if p.chosen(v)}
        self.normal += [distance(v) for v in conn.simulation.getDepartedIDList() if v not in chosen]
        self.collisions += conn.simulation.getCollidingVehiclesNumber()


@pytest.mark.parametrize("share", [0.0, 0.5, 1.0])
def test_perturbation_moves_the_share_to_50_m_before_the_stop_line(share):
    from forl_ma.envs import intersection_v0

    env = intersection_v0.parallel_env(episode_seconds=600, perturbation_share=share, vehicle_records=False)
    watch = _Watch()
    env.add_step_listener(watch)
    try:
        env.reset(seed=3)
        for t in range(199):  # the 200th step ends the episode and closes SUMO
            env.step({"A0": t // 10 % 4})
        assert all(d > 200 for d in watch.normal)  # vehicles not chosen enter far upstream
        assert share == 1.0 or len(watch.normal) > 40
        assert watch.collisions == 0
        if share == 0.0:
            assert env.perturbation is None and not watch.at_move
            return
        p = env.perturbation
        assert all(d == pytest.approx(50.0) for d in watch.at_move.values())  # placed 50 m before the stop line
        assert all(50.0 - 20.0 < d <= 50.0 for d in watch.after_move.values() if d >= 0)  # and driving on from there
        # about ρ of the vehicles are chosen; a few find no free place before they are close (skipped)
        chosen = len(p.moved) + p.skipped + len(p._pending)
        assert chosen / p.departed == pytest.approx(share, abs=0.1)
        assert len(p.moved) >= 0.7 * chosen
    finally:
        env.close()
    with pytest.raises(ValueError, match="perturbation_share"):
        intersection_v0.parallel_env(perturbation_share=1.5)
