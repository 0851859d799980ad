"""Groups of agents with different spaces: one policy per group, trained in lockstep."""

import json

import numpy as np
import pytest
import torch as th
from stable_baselines3 import A2C, PPO

from forl_ma.agents.groups import GroupedVecEnv, group_agents, learn_groups
from forl_ma.agents.vec_env import WorkerError
from forl_ma.testing.toy_envs import ToyEnv


def _two_kinds():
    return ToyEnv(length=8, agents=("d0", "d1", "c0"))  # Discrete(3) walkers, a Box(2) agent


def _scripted(obs, info):
    return 2


def test_group_agents_groups_by_spaces_and_names_groups_after_agents():
    assert group_agents(_two_kinds) == {"d": ["d0", "d1"], "c": ["c0"]}
    assert group_agents(_two_kinds, partners={"d1": "random"}) == {"d": ["d0"], "c": ["c0"]}
    assert group_agents(lambda: ToyEnv(agents=("d", "c"))) == {"d": ["d"], "c": ["c"]}


@pytest.mark.parametrize("subprocess", [False, True])
def test_two_groups_of_different_spaces_train_and_each_policy_changes(subprocess):
    genv = GroupedVecEnv([_two_kinds, _two_kinds], groups="auto", subprocess=subprocess)
    try:
        assert json.loads(json.dumps(genv.grouping())) == {"groups": {"d": ["d0", "d1"], "c": ["c0"]}, "partners": {}}
        assert genv.vec_envs["d"].num_envs == 4 and genv.vec_envs["c"].num_envs == 2
        assert genv.vec_envs["c"].action_space.shape == (2,)
        models = {
            g: PPO("MlpPolicy", v, n_steps=64, batch_size=128, n_epochs=1, seed=0) for g, v in genv.vec_envs.items()
        }
        before = {g: [p.detach().clone() for p in m.policy.parameters()] for g, m in models.items()}
        learn_groups(models, 1000)
        # equal rollouts for both groups: ceil(1000 / (64 · 6)) = 3 rollouts of 64 env steps
        assert {g: m.num_timesteps for g, m in models.items()} == {"d": 3 * 64 * 4, "c": 3 * 64 * 2}
        for g, m in models.items():
            assert any(not th.equal(a, b) for a, b in zip(before[g], m.policy.parameters())), g
            assert len(m.ep_info_buffer) > 0  # episodes (8 steps) finished and were reported
        # the envs saw one action per agent and step, from the right group (d: ints, c: 2-vectors)
        (received,) = genv.vec_envs["d"].get_attr("received", indices=[0])
        assert len(received) == 3 * 64
        assert all(np.shape(s["d0"]) == () and np.shape(s["c0"]) == (2,) for s in received)
    finally:
        genv.close()


def test_mixed_team_with_scripted_partner_in_a_group_setting():
    genv = GroupedVecEnv([_two_kinds], groups={"walkers": ["d0"], "box": ["c0"]}, partners={"d1": _scripted})
    models = {
        "walkers": A2C("MlpPolicy", genv.vec_envs["walkers"], n_steps=16, seed=1),
        "box": A2C("MlpPolicy", genv.vec_envs["box"], n_steps=16, seed=1),
    }
    learn_groups(models, 320)
    (received,) = genv.vec_envs["box"].get_attr("received")
    assert len(received) == 160 and all(s["d1"] == 2 for s in received)
    assert genv.grouping()["partners"]["d1"].endswith("test_groups._scripted")
    genv.close()


def test_groups_step_together_or_fail_clearly():
    with pytest.raises(ValueError, match="identical spaces; in group 'all' agent 'c0'"):
        GroupedVecEnv([_two_kinds], groups={"all": ["d0", "d1", "c0"]})
    genv = GroupedVecEnv([_two_kinds])
    try:
        with pytest.raises(RuntimeError, match="stepped alone"):
            genv.vec_envs["d"].reset()
        obs = genv.reset()
        assert obs["d"].shape == (2, 2) and obs["c"].shape == (1, 2)
        out = genv.step({"d": np.array([0, 1]), "c": np.zeros((1, 2), np.float32)})
        assert out["d"][1].tolist() == [1.0, 1.0] and out["c"][3][0]["agent"] == "c0"
        models = {
            "d": PPO("MlpPolicy", genv.vec_envs["d"], n_steps=32),
            "c": PPO("MlpPolicy", genv.vec_envs["c"], n_steps=64),
        }
        with pytest.raises(ValueError, match="same n_steps"):
            learn_groups(models, 100)
        with pytest.raises(ValueError, match=r"groups \['c'\] have no model"):
            learn_groups({"d": models["d"]}, 100)
    finally:
        genv.close()


def test_a_worker_error_stops_every_group_with_that_error():
    class Fails(ToyEnv):
        def step(self, actions):
            if self.t == 5:
                raise RuntimeError("env broke at t=5")
            return super().step(actions)

    genv = GroupedVecEnv([lambda: Fails(length=8, agents=("d0", "c0"))])
    models = {g: PPO("MlpPolicy", v, n_steps=16, batch_size=16) for g, v in genv.vec_envs.items()}
    with pytest.raises(RuntimeError, match="env broke at t=5"):
        learn_groups(models, 64)
    with pytest.raises(WorkerError, match="needs reset"):
        genv.step({"d": np.array([0]), "c": np.zeros((1, 2), np.float32)})
    assert genv.reset()["d"].shape == (1, 2)
    genv.close()
