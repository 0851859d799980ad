"""ParallelVecEnv: parameter-sharing slots, seeding, SB3 episode conventions, workers."""

import functools
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback

from forl_ma.agents.vec_env import ParallelVecEnv, WorkerError
from forl_ma.envs import make_parallel_env
from forl_ma.forl import FoRLWrapper
from forl_ma.testing.toy_envs import ToyEnv


def _toy_disc(length=3):
    return ToyEnv(length=length, agents=("d0", "d1"))


def test_slots_are_agents_of_all_copies_and_episode_conventions():
    venv = ParallelVecEnv([_toy_disc, _toy_disc])
    assert venv.num_envs == 4
    assert venv.slot_agents == [(0, "d0"), (0, "d1"), (1, "d0"), (1, "d1")]
    obs = venv.reset()
    assert obs.shape == (4, 2)
    for _ in range(3):
        obs, rew, dones, infos = venv.step(np.array([0, 1, 2, 0]))
    assert dones.all()
    assert all(i["TimeLimit.truncated"] for i in infos)
    np.testing.assert_array_equal(infos[0]["terminal_observation"], [3.0, 0.0])
    assert infos[1]["episode"] == {"r": 3.0, "l": 3, "t": pytest.approx(infos[1]["episode"]["t"])}
    np.testing.assert_array_equal(obs[:, 0], 0.0)  # auto-reset observation
    assert infos[3]["agent"] == "d1" and infos[3]["env_index"] == 1
    venv.close()


def test_seed_makes_resets_reproducible_and_copies_differ():
    f = functools.partial(make_parallel_env, "lunarlander_v0")
    a, b = ParallelVecEnv([f, f]), ParallelVecEnv([f, f])
    a.seed(7)
    b.seed(7)
    oa, ob = a.reset(), b.reset()
    np.testing.assert_array_equal(oa, ob)
    assert not np.array_equal(oa[0], oa[1])  # env i uses seed + i
    a.close()
    b.close()


def test_heterogeneous_spaces_are_rejected_with_a_reason():
    with pytest.raises(ValueError, match="parameter sharing"):
        ParallelVecEnv([lambda: ToyEnv(agents=("d", "c"))])


def test_dead_slots_until_the_env_ends():
    class EarlyExit(ToyEnv):
        def step(self, actions):
            obs, rew, term, trunc, infos = super().step(actions)
            if self.t == 1:  # agent d1 terminates early
                term["d1"] = True
                self.agents = [a for a in self.agents if a != "d1"]
            return obs, rew, term, trunc, infos

    venv = ParallelVecEnv([lambda: EarlyExit(length=3, agents=("d0", "d1"))])
    venv.reset()
    _, _, dones, infos = venv.step(np.array([0, 0]))
    assert dones.tolist() == [False, True] and "episode" in infos[1]
    obs, rew, dones, infos = venv.step(np.array([0, 0]))
    assert infos[1]["dead"] and dones[1] and rew[1] == 0 and np.all(obs[1] == 0)
    venv.close()


def _failing_env():
    raise RuntimeError("no network file here")


def test_subprocess_workers_run_and_report_errors():
    f = functools.partial(make_parallel_env, "lunarlander_v0")
    venv = ParallelVecEnv([f, f], subprocess=True)
    venv.seed(1)
    obs = venv.reset()
    local = ParallelVecEnv([f, f])
    local.seed(1)
    np.testing.assert_array_equal(obs, local.reset())
    obs, _, _, _ = venv.step(np.array([0, 2]))
    assert obs.shape == (2, 8)
    procs = venv.processes
    assert len(procs) == 2
    venv.close()
    local.close()
    assert not any(p.is_alive() for p in procs)
    with pytest.raises(WorkerError, match="no network file here"):
        ParallelVecEnv([_failing_env], subprocess=True)


def test_forl_wrapped_env_in_vec_env_exposes_forecast_infos():
    f = functools.partial(lambda: FoRLWrapper(make_parallel_env("lunarlander_v0"), horizon=3, kappa=0.1))
    venv = ParallelVecEnv([f])
    venv.reset()
    assert venv.action_space.nvec.tolist() == [4, 4, 4]
    _, _, _, infos = venv.step(np.array([[0, 1, 2]]))
    assert {"r_env", "r_pred", "forecast"} <= set(infos[0])
    venv.close()


# Staying in step after failures --------------------------------------------------------------

_lunar = functools.partial(make_parallel_env, "lunarlander_v0")


def _seeded(venv, seed=5):
    venv.seed(seed)
    return venv.reset()


@pytest.mark.parametrize("subprocess", [False, True])
def test_invalid_action_in_one_worker_then_step_refused_until_reset(subprocess):
    venv = ParallelVecEnv([_lunar, _lunar], subprocess=subprocess)
    ref = ParallelVecEnv([_lunar, _lunar])
    try:
        _seeded(venv), _seeded(ref)
        venv.step(np.array([0, 1]))
        with pytest.raises(Exception, match="action|contain|invalid") as bad:
            venv.step(np.array([0, 99]))  # copy 1 rejects its action; copy 0 has stepped
        if subprocess:
            assert isinstance(bad.value, WorkerError) and bad.value.worker == 1
        # a correct step now would act on observations the caller never saw: refused, same cause
        with pytest.raises(WorkerError, match="needs reset") as again:
            venv.step(np.array([0, 1]))
        assert str(bad.value).splitlines()[0].split(": ")[-1] in str(again.value)
        # reset recovers; every reply is current (nothing one step late)
        np.testing.assert_array_equal(_seeded(venv, 9), _seeded(ref, 9))
        for actions in ([0, 1], [2, 3], [1, 1]):
            obs, rew, _, _ = venv.step(np.array(actions))
            r_obs, r_rew, _, _ = ref.step(np.array(actions))
            np.testing.assert_array_equal(obs, r_obs)
            np.testing.assert_array_equal(rew, r_rew)
    finally:
        venv.close()
        ref.close()


class _KillWorker(BaseCallback):
    """Kills worker 1 with SIGKILL after ``at`` training steps (a crash mid-rollout)."""

    def __init__(self, at):
        super().__init__()
        self.at, self.victim = at, None

    def _on_step(self):
        if self.n_calls == self.at:
            self.victim = self.training_env.processes[1]
            os.kill(self.victim.pid, signal.SIGKILL)
        return True


def test_killed_worker_is_named_with_its_signal_and_reset_replaces_it():
    venv = ParallelVecEnv([_lunar, _lunar], subprocess=True)
    try:
        model = PPO("MlpPolicy", venv, n_steps=32, batch_size=64, n_epochs=1, seed=0)
        kill = _KillWorker(at=10)
        with pytest.raises(WorkerError, match=r"worker 1 \(pid \d+\) died: killed by signal 9 \(SIGKILL\)") as err:
            model.learn(64, callback=kill)
        victim = kill.victim
        assert err.value.worker == 1 and err.value.exitcode == -signal.SIGKILL
        with pytest.raises(WorkerError, match="needs reset.*SIGKILL"):
            venv.step(np.array([0, 1]))
        obs = _seeded(venv)
        assert obs.shape == (2, 8) and venv.processes[1].pid != victim.pid and venv.processes[1].is_alive()
        obs, _, _, _ = venv.step(np.array([0, 1]))
        assert obs.shape == (2, 8)
    finally:
        venv.close()


def test_killed_libsumo_worker_is_a_worker_error_not_a_broken_pipe():
    f = functools.partial(make_parallel_env, "intersection_v0", episode_seconds=60)
    venv = ParallelVecEnv([f, f], subprocess=True)
    try:
        _seeded(venv)
        venv.step(np.array([0, 0]))
        os.kill(venv.processes[0].pid, signal.SIGKILL)
        with pytest.raises(WorkerError, match=r"worker 0 .*SIGKILL"):
            for _ in range(3):
                venv.step(np.array([1, 1]))
        obs = _seeded(venv)
        obs, _, _, infos = venv.step(np.array([1, 1]))
        assert obs.shape[0] == 2 and infos[0]["agent"] == "A0"
    finally:
        venv.close()


_SCRIPT = """
import functools
from forl_ma.agents.vec_env import ParallelVecEnv
from forl_ma.envs import make_parallel_env

def run():
    venv = ParallelVecEnv([functools.partial(make_parallel_env, "lunarlander_v0")], subprocess=True)
    print("obs", venv.reset().shape)
    venv.close()
"""


def test_script_without_main_guard_gets_a_clear_error_at_once(tmp_path):
    unguarded, guarded = tmp_path / "unguarded.py", tmp_path / "guarded.py"
    unguarded.write_text(_SCRIPT + "\nrun()\n")
    # the guarded script checks only the guard itself (starting workers costs a fork server)
    guarded.write_text(
        "from forl_ma.agents.workers import check_main_guard\n"
        "if __name__ == '__main__':\n    check_main_guard()\n    print('guard ok')\n"
    )
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])}
    bad = subprocess.run(
        [sys.executable, str(unguarded)], capture_output=True, text=True, env=env, timeout=120, check=False
    )
    assert bad.returncode != 0
    assert "unguarded.py, line" in bad.stderr and 'if __name__ == "__main__":' in bad.stderr
    good = subprocess.run(
        [sys.executable, str(guarded)], capture_output=True, text=True, env=env, timeout=120, check=False
    )
    assert good.returncode == 0 and "guard ok" in good.stdout, good.stderr
