"""Masked training on a traffic light that forbids actions: a 5 s yellow (longer than the 3 s
decision step) and ``min_green=10``. Without masks the learners crash at the second decision
(the env rejects a forbidden phase); with them PPO, FoRL-PPO and FoRL-A2C train, never propose
a forbidden action, evaluate, checkpoint and resume."""

import numpy as np
import pytest
import torch as th
from sb3_contrib import MaskablePPO
from stable_baselines3.common.callbacks import BaseCallback

from forl_ma.agents.forl_ppo import FoRLA2C, FoRLPPO
from forl_ma.agents.groups import GroupedVecEnv, learn_groups
from forl_ma.agents.vec_env import ParallelVecEnv
from forl_ma.envs.spec import build_env
from forl_ma.forl import FoRLWrapper
from forl_ma.runs import run_folder
from forl_ma.runs.evaluation import evaluate_policy
from forl_ma.runs.rollout import as_policies, rollout
from forl_ma.runs.run_folder import latest_checkpoint, status
from forl_ma.runs.training import build_model, build_vec_env, load_run, resume, train
from forl_ma.testing.toy_envs import ToyEnv
from tests.configs import run_config

#: the timings that make the light forbid actions (yellow 5 s > delta_t 3 s, min green 10 s)
MASKED_TRAFFIC = {"yellow_time": 5, "min_green": 10, "episode_seconds": 240}
SMALL = dict(n_envs=1, subprocess=True, algo_kwargs=dict(n_steps=256, batch_size=128, n_epochs=2))
A2C_SMALL = dict(n_envs=1, subprocess=True, algo="a2c", algo_kwargs=dict(n_steps=16))


def _raw_mask(info: dict) -> np.ndarray | None:
    """The env's mask for the executed action, read straight from an info (FoRL: slot 0)."""
    info = info.get("reset_info", info)
    mask = info.get("action_mask")
    if mask is None:
        return None
    return np.asarray(mask[0] if isinstance(mask, tuple) else mask, dtype=bool)


class ProposalCheck(BaseCallback):
    """Every executed action of the training rollouts against the mask the env gave for that
    decision (the infos of the step before); counts the decisions where a choice was forbidden."""

    def __init__(self):
        super().__init__()
        self.masks: list[np.ndarray | None] | None = None
        self.constrained = self.checked = 0
        self.forecast_masks_all_ones = True

    def _on_rollout_start(self) -> None:
        if self.masks is None:
            self.masks = [_raw_mask(i) for i in self.training_env.reset_infos]

    def _on_step(self) -> bool:
        actions = np.asarray(self.locals["actions"])
        for i, mask in enumerate(self.masks):
            executed = int(np.reshape(actions[i], -1)[0])
            assert mask is not None, "the env must report masks under these timings"
            assert mask[executed], f"slot {i} proposed {executed}, forbidden by {mask.astype(int)}"
            self.checked += 1
            self.constrained += int(not mask.all())
        learner_masks = self.locals.get("action_masks")
        if learner_masks is not None and actions.ndim == 2:  # FoRL: (slots, L · n) → forecast slots
            per_slot = np.asarray(learner_masks).reshape(len(actions), actions.shape[1], -1)
            self.forecast_masks_all_ones &= bool(per_slot[:, 1:].all())
        self.masks = [_raw_mask(i) for i in self.locals["infos"]]
        return True


@pytest.mark.slow
@pytest.mark.parametrize(
    "method, fields, cls",
    [
        ("ppo", SMALL, MaskablePPO),
        ("rc+lc", {**SMALL, "horizon": 3}, FoRLPPO),
        ("rc+lc", {**A2C_SMALL, "horizon": 3}, FoRLA2C),
    ],
    ids=["ppo", "forl-ppo", "forl-a2c"],
)
def test_masked_learners_train_and_never_propose_a_forbidden_action(method, fields, cls):
    """The trainer's own vec env and model (``build_vec_env``/``build_model``, as ``forl-ma
    train``): 1,024 steps without the env rejecting anything, every proposal checked against
    the env's mask; then sampled evaluation episodes, whose every action is checked too."""
    cfg = run_config(method=method, env="intersection_v0", env_kwargs=MASKED_TRAFFIC, **fields).resolved()
    venv = build_vec_env(cfg)
    try:
        assert venv.action_masking
        model = build_model(cfg, venv)
        assert type(model) is cls
        check = ProposalCheck()
        model.learn(1024, callback=check)
    finally:
        venv.close()
    assert check.checked >= 1024 and check.constrained > 100  # masks did forbid choices, often
    assert check.forecast_masks_all_ones  # only the executed slot is masked (FoRL)
    env = build_env(cfg.env)
    try:
        proposals, constrained, masks = 0, 0, None
        for step in rollout(env, as_policies(model, env.possible_agents, deterministic=False), episodes=1):
            for a, act in step.actions.items():
                if masks is not None:  # (the first decision's mask is the reset's, which rollout keeps)
                    assert _raw_mask(masks[a])[int(np.reshape(act, -1)[0])]
                    constrained += int(not _raw_mask(masks[a]).all())
                proposals += 1
            masks = step.infos
    finally:
        env.close()
    assert constrained > 10
    assert evaluate_policy(model, cfg.env, episodes=1, deterministic=False)["episode_length_mean"] == proposals


def test_unmasked_env_keeps_the_unmasked_learners_and_pays_nothing():
    """Default timings forbid nothing: plain PPO stays SB3's PPO, the vec env exposes no masks
    (sb3-contrib's is_masking_supported says False) and the FoRL update is the unmasked one."""
    cfg = run_config(method="ppo", env="intersection_v0", env_kwargs={"episode_seconds": 60}, **SMALL).resolved()
    venv = build_vec_env(cfg)
    try:
        assert not venv.action_masking and not venv.has_attr("action_masks")
        assert type(build_model(cfg, venv)).__name__ == "PPO"
    finally:
        venv.close()


def test_forecast_slots_stay_unmasked_and_the_executed_slot_is_masked():
    """The choice documented in forl_ma.agents.masking: the wrapper masks slot 0 only; the
    policy forbids slot 0's masked choices and leaves every forecast head's distribution as it is."""
    horizon, n = 3, 3
    venv = ParallelVecEnv([lambda: FoRLWrapper(ToyEnv(agents=("d",), action_mask=[0, 1, 0]), horizon=horizon)])
    try:
        venv.reset()
        masks = venv.env_method("action_masks")
        assert np.array_equal(np.stack(masks), [[0, 1, 0] + [1] * n * (horizon - 1)])
        model = FoRLPPO("MlpPolicy", venv, seed=0, n_steps=8, batch_size=8)
        obs = th.as_tensor(np.zeros((1, *venv.observation_space.shape), np.float32))
        free = model.policy.get_distribution(obs).joint.probs[0]
        masked = model.policy.get_distribution(obs, np.stack(masks)).joint.probs[0]
        assert th.allclose(masked[1:], free[1:]) and masked[0, 1] == 1.0 and masked[0, [0, 2]].sum() == 0
        actions, _ = model.predict(np.zeros(venv.observation_space.shape, np.float32), action_masks=masks[0])
        assert actions[0] == 1
        model.learn(16)  # the masked rollout + update run on the toy env
        assert model.rollout_buffer.has_masks and (model.rollout_buffer.actions[..., 0] == 1).all()
    finally:
        venv.close()


@pytest.mark.slow
def test_masked_ppo_checkpoint_resumes_as_maskable_ppo(tmp_path, monkeypatch):
    """An interrupted masked run resumes from its safetensors checkpoint as MaskablePPO (the
    class stored with the weights) and finishes; the weights at the checkpoint are restored."""
    cfg = run_config(method="ppo", env="intersection_v0", env_kwargs=MASKED_TRAFFIC, timesteps=768, **SMALL)
    original = run_folder.CheckpointCallback._on_rollout_start
    saved = {}

    def stop_at_512(self):
        original(self)
        if self.model.num_timesteps == 512:
            saved.update({k: v.clone() for k, v in self.model.policy.state_dict().items()})
            raise KeyboardInterrupt

    monkeypatch.setattr(run_folder.CheckpointCallback, "_on_rollout_start", stop_at_512)
    with pytest.raises(KeyboardInterrupt):
        train(cfg, tmp_path / "run", print_every_s=None, checkpoint_every=256)
    monkeypatch.undo()
    assert status(tmp_path / "run") == "interrupted" and int(latest_checkpoint(tmp_path / "run").name) == 512
    _, at_checkpoint = load_run(tmp_path / "run")
    assert isinstance(at_checkpoint, MaskablePPO)
    for k, v in at_checkpoint.policy.state_dict().items():
        assert th.equal(v, saved[k]), k
    resume(tmp_path / "run", print_every_s=None)
    assert status(tmp_path / "run") == "finished"
    assert load_run(tmp_path / "run")[1].num_timesteps == 768


def _masked_two_kinds():
    """Discrete agents d0, d1 whose middle choice is forbidden and a Box agent c0, all FoRL."""
    return FoRLWrapper(ToyEnv(length=6, agents=("d0", "d1", "c0"), action_mask=[1, 0, 1]), horizon=2)


def test_masks_flow_through_grouped_vec_envs_and_box_groups_stay_unmasked():
    """One policy per group (GroupedVecEnv/learn_groups): the discrete group trains masked and
    never executes the forbidden action; the Box group has no masks at all."""
    genv = GroupedVecEnv([_masked_two_kinds, _masked_two_kinds], groups="auto")
    try:
        discrete, box = genv.vec_envs["d"], genv.vec_envs["c"]
        assert discrete.action_masking and not box.action_masking and not box.has_attr("action_masks")
        models = {
            g: FoRLPPO("MlpPolicy", v, horizon=2, seed=0, n_steps=16, batch_size=16) for g, v in genv.vec_envs.items()
        }
        learn_groups(models, 96)
        assert discrete.env_method("action_masks")[0].tolist() == [True, False, True, True, True, True]
        assert models["d"].rollout_buffer.has_masks and not hasattr(models["c"].rollout_buffer, "has_masks")
        assert (models["d"].rollout_buffer.actions[..., 0] != 1).all()  # executed slot: never the masked 1
        assert (models["d"].rollout_buffer.actions[..., 1] == 1).any()  # forecast slot: unmasked
    finally:
        genv.close()
