"""The SB3 code FoRL copies stays honest: FoRLPPO.train / FoRLA2C.train are SB3's installed
``train`` bodies plus marked FoRL insertions, and with λ = 0 they update bit-identically."""

import inspect
import textwrap

import pytest
import torch as th
from stable_baselines3 import A2C, PPO

from forl_ma.agents.forl_ppo import FoRLA2C, FoRLPPO
from forl_ma.agents.policies import FoRLActorCriticPolicy
from forl_ma.agents.vec_env import ParallelVecEnv
from forl_ma.forl import FoRLWrapper
from forl_ma.testing.toy_envs import ToyEnv


def strip_forl_insertions(source: str) -> str:
    """Drop ``# --- FoRL: … ---`` … ``# --- end FoRL ---`` blocks; restore ``# SB3: `` lines."""
    out, inside = [], False
    for line in source.splitlines():
        text = line.strip()
        if text.startswith("# --- FoRL:"):
            assert not inside, "nested FoRL block"
            inside = True
        elif text == "# --- end FoRL ---":
            assert inside, "end FoRL without start"
            inside = False
        elif not inside:
            out.append(line.replace("# SB3: ", "", 1) if text.startswith("# SB3: ") else line)
    assert not inside, "unterminated FoRL block"
    return "\n".join(out).rstrip() + "\n"


@pytest.mark.parametrize("ours, sb3", [(FoRLPPO, PPO), (FoRLA2C, A2C)])
def test_copied_train_body_is_sb3s_installed_source_plus_marked_insertions(ours, sb3):
    copied = textwrap.dedent(inspect.getsource(ours.train))
    assert "# --- FoRL:" in copied  # the insertions exist and are marked
    assert strip_forl_insertions(copied) == textwrap.dedent(inspect.getsource(sb3.train)).rstrip() + "\n"


def test_strip_catches_an_unmarked_change():
    changed = textwrap.dedent(inspect.getsource(FoRLPPO.train)).replace("clip_fractions = []", "clip_fractions = [0]")
    assert strip_forl_insertions(changed) != textwrap.dedent(inspect.getsource(PPO.train)).rstrip() + "\n"


def _venv(agents, horizon=2):
    return ParallelVecEnv([lambda: FoRLWrapper(ToyEnv(length=7, agents=agents), horizon=horizon, kappa=0.1)])


@pytest.mark.parametrize("ours, sb3, extra", [(FoRLPPO, PPO, {"batch_size": 8, "n_epochs": 2}), (FoRLA2C, A2C, {})])
@pytest.mark.parametrize("agents, policy", [(("d",), FoRLActorCriticPolicy), (("c",), "MlpPolicy")])
def test_lambda_zero_update_is_bit_identical_to_sb3(ours, sb3, extra, agents, policy):
    """Same env, seed and n_steps: after one learn() (rollout + update) every parameter tensor
    equals SB3's exactly. Discrete: both use the FoRL policy (its batched head samples with
    its own RNG calls); continuous: SB3's own MlpPolicy on both sides."""
    params = {}
    for cls in (ours, sb3):
        venv = _venv(agents)
        model = cls(policy, venv, seed=3, n_steps=16, **extra)
        model.learn(32)
        params[cls] = {k: v.clone() for k, v in model.policy.state_dict().items()}
        venv.close()
    first = next(iter(params.values()))
    assert first.keys() == params[sb3].keys()
    for key in first:
        assert th.equal(params[ours][key], params[sb3][key]), key
    # and λ > 0 does change the update (the comparison can fail)
    venv = _venv(agents)
    model = ours(policy, venv, seed=3, n_steps=16, lam=1.0, **extra)
    model.learn(32)
    assert any(not th.equal(v, params[sb3][k]) for k, v in model.policy.state_dict().items())
    venv.close()
