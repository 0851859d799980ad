"""forl_ma.testing.check_env: passes on third-party PettingZoo envs and on the toy env, and fails,
naming the invariant, on deliberately broken envs and wrappers (one per invariant)."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium import spaces

from forl_ma.forl import FoRLWrapper
from forl_ma.testing import ToyEnv, check_env
from forl_ma.testing.check import (
    EXECUTED,
    FEEDBACK_RESET,
    FEEDBACK_STEP,
    MASKS,
    PASSTHROUGH,
    RPRED,
    SPACES,
    main,
    resolve_env_spec,
)


def toy():
    return ToyEnv(length=5, agents=("d", "c", "d2"), action_mask=[1, 0, 1])


def failed(report) -> dict[str, str]:
    return {r.name: r.reason for r in report.failures}


def test_toy_env_passes_every_check_including_masks_and_passthrough():
    report = check_env(toy, cycles=12)
    assert report.ok, report.format_table()
    assert report.status(MASKS) == "pass" and report.status(PASSTHROUGH) == "pass"
    assert report.status(RPRED) == "pass" and report.status("forl: seed test") == "pass"


THIRD_PARTY = [
    pytest.param(
        "pettingzoo.sisl.pursuit_v6",
        {"max_cycles": 8, "n_pursuers": 3, "n_evaders": 4, "x_size": 8, "y_size": 8},
        id="pursuit_v6",
    ),
    pytest.param("pettingzoo.sisl.multiwalker_v10", {"max_cycles": 8}, id="multiwalker_v10"),
    pytest.param("mpe2.simple_spread_v4", {"max_cycles": 8}, id="mpe2_simple_spread_v4"),
]


@pytest.mark.parametrize("spec, kwargs", THIRD_PARTY)
def test_third_party_envs_pass(spec, kwargs):
    pytest.importorskip(spec.rsplit(".", 1)[0])
    report = check_env(spec, env_kwargs=kwargs, cycles=8)
    assert report.ok, report.format_table()
    assert report.status(SPACES) == "pass" and report.status(FEEDBACK_STEP) == "pass"


def test_main_prints_the_table_and_exits_non_zero_on_failure(capsys):
    assert main(["forl_ma.testing.toy_envs:ToyEnv", "--cycles", "5"]) == 0
    assert "0 failed" in capsys.readouterr().out
    assert main(["tests.test_check_env:NewSpaceEachCall", "--cycles", "5"]) == 1
    out = capsys.readouterr().out
    assert "raw: parallel_api_test" in out and "FAIL" in out and "same space object" in out


def test_bad_specs_and_arguments_are_named():
    with pytest.raises(ValueError, match="nosuch_v0"):
        resolve_env_spec("nosuch_v0")
    with pytest.raises(ValueError, match="no callable 'nothing'"):
        resolve_env_spec("forl_ma.testing.toy_envs:nothing")
    with pytest.raises(ValueError, match="horizon"):
        check_env(toy, horizon=1)
    with pytest.raises(ValueError, match="kappa"):
        check_env(toy, kappa=0.0)


# ------------------------------------------------------------------ broken envs: PettingZoo's tests
class NewSpaceEachCall(ToyEnv):
    """observation_space builds a new object per call (breaks space seeding)."""

    def observation_space(self, agent):
        return spaces.Box(-100, 100, (2,), np.float32)


class IgnoresSeed(ToyEnv):
    """Observations from an RNG that reset(seed=...) does not seed."""

    _global = np.random.default_rng()

    def reset(self, seed=None, options=None):
        obs, infos = super().reset(seed=seed, options=options)
        return {a: self._global.uniform(-1, 1, 2).astype(np.float32) for a in obs}, infos


def test_new_space_object_per_call_fails_the_api_tests():
    report = check_env(lambda: NewSpaceEachCall(length=4), cycles=5)
    assert "raw: parallel_api_test" in failed(report)
    assert "same space object" in failed(report)["raw: parallel_api_test"]


def test_unseeded_env_fails_the_seed_test_raw_and_wrapped():
    report = check_env(lambda: IgnoresSeed(length=4), cycles=5)
    assert {"raw: seed test", "forl: seed test"} <= set(failed(report))


# ------------------------------------------------------------------ broken wrappers: one per FoRL invariant
class StaleFeedback(FoRLWrapper):
    """Feeds back the forecasts of the step before the previous one."""

    def _augment_obs(self, agent, obs, forecasts):
        stale = getattr(self, "stale", {})
        out = super()._augment_obs(agent, obs, stale.get(agent))
        stale[agent] = forecasts
        self.stale = stale
        return out


class FeedbackAtReset(FoRLWrapper):
    def _augment_obs(self, agent, obs, forecasts):
        out = super()._augment_obs(agent, obs, forecasts)
        if forecasts is None and out.shape[0] > 2:
            out = out.copy()
            out[-1] = 1.0
        return out


class NoDecay(FoRLWrapper):
    """Computes RC with β = 1 whatever β was asked for."""

    def __init__(self, env, **kwargs):
        super().__init__(env, **kwargs)
        for st in self._state.values():
            st.ledger._weights = [self.kappa] * (self.horizon - 1)


class ExecutesLast(FoRLWrapper):
    """Executes the announcement's second element instead of its first."""

    def step(self, actions):
        def shifted(agent, action):
            space = self.env.action_space(agent)
            size = 1 if isinstance(space, spaces.Discrete) else int(space.shape[0])
            return np.roll(np.asarray(action), -size)

        return super().step({a: shifted(a, x) if a in self.forl_agents else x for a, x in actions.items()})


class WrongObservationBounds(FoRLWrapper):
    def __init__(self, env, **kwargs):
        super().__init__(env, **kwargs)
        for st in self._state.values():
            box = st.observation_space
            st.observation_space = spaces.Box(box.low - 1, box.high, dtype=box.dtype)


class TouchesOthers(FoRLWrapper):
    def step(self, actions):
        obs, rew, term, trunc, infos = super().step(actions)
        for a in obs:
            if a not in self.forl_agents:
                rew[a] = rew[a] + 1.0
        return obs, rew, term, trunc, infos


class MaskOnEverySlot(FoRLWrapper):
    def _augment_mask(self, mask):
        mask = np.asarray(mask, dtype=np.int8)
        return tuple(mask for _ in range(self.horizon))


@pytest.mark.parametrize(
    "wrapper, invariant",
    [
        (StaleFeedback, FEEDBACK_STEP),
        (FeedbackAtReset, FEEDBACK_RESET),
        (NoDecay, RPRED),
        (ExecutesLast, EXECUTED),
        (WrongObservationBounds, SPACES),
        (TouchesOthers, PASSTHROUGH),
        (MaskOnEverySlot, MASKS),
    ],
)
def test_broken_wrapper_fails_naming_its_invariant(wrapper, invariant):
    report = check_env(toy, wrapper=wrapper, cycles=12, seed_test="off")
    assert invariant in failed(report), report.format_table()
    assert failed(report)[invariant]  # with a reason
    assert "forl: parallel_api_test" not in failed(report) or invariant == SPACES
