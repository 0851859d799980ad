"""SB3 ``VecEnv`` over copies of a PettingZoo ``ParallelEnv``: parameter sharing across agents.

Every (env copy, agent) pair is one slot of the VecEnv, so a policy trained on it is shared by
all agents, which must therefore have identical observation and action spaces. With
``subprocess=True`` each env copy lives in its own worker process: libsumo holds one simulation
per process, so SUMO envs need this to run several simulations at once.

Why not SuperSuit: ``concat_vec_envs_v1`` has no ``seed()`` (SB3's ``PPO(seed=...)`` fails), its
``black_death`` never ends truncation-only episodes, and its Markov vector env loses the
terminal observation that SB3 needs to bootstrap truncated episodes. This one keeps SB3's
conventions: ``infos[i]["terminal_observation"]``, ``"TimeLimit.truncated"`` and a
Monitor-style ``"episode"`` entry ({"r": return, "l": length, "t": wall s}).

An agent that leaves before the rest of its env is done keeps its slot "dead" until the env
ends: zero observation, zero reward, ``done=True`` every step (no bootstrapping, no episode
entry), ``infos[i]["dead"] = True``.
"""

from __future__ import annotations

import multiprocessing as mp
import time
import traceback
from typing import Any, Callable, Sequence

import numpy as np
from pettingzoo import ParallelEnv
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

EnvFactory = Callable[[], ParallelEnv]


class _EnvRunner:
    """One ParallelEnv with auto-reset, speaking in per-agent arrays (what a worker runs)."""

    def __init__(self, env_fn: EnvFactory):
        self.env = env_fn()
        self.agents = list(self.env.possible_agents)
        self.obs_space = self.env.observation_space(self.agents[0])
        self._zero_obs = np.zeros(self.obs_space.shape, dtype=self.obs_space.dtype)
        self._ret = np.zeros(len(self.agents))
        self._len = np.zeros(len(self.agents), dtype=np.int64)
        self._t0 = time.time()

    def spaces(self):
        return [(self.env.observation_space(a), self.env.action_space(a)) for a in self.agents], getattr(
            self.env, "render_mode", None
        )

    def reset(self, seed: int | None, options: dict | None):
        obs, infos = self.env.reset(seed=seed, options=options or None)
        self._ret[:] = 0.0
        self._len[:] = 0
        return self._stack(obs), [dict(infos.get(a, {})) for a in self.agents]

    def step(self, actions: Sequence[Any]):
        live = set(self.env.agents)
        obs, rew, term, trunc, infos = self.env.step({a: actions[i] for i, a in enumerate(self.agents) if a in live})
        n = len(self.agents)
        rewards = np.zeros(n, dtype=np.float32)
        dones = np.zeros(n, dtype=bool)
        out_infos: list[dict] = []
        for i, a in enumerate(self.agents):
            if a not in live:  # dead slot
                dones[i] = True
                out_infos.append({"dead": True})
                continue
            info = dict(infos.get(a, {}))
            rewards[i] = rew.get(a, 0.0)
            self._ret[i] += rewards[i]
            self._len[i] += 1
            if term.get(a, False) or trunc.get(a, False):
                dones[i] = True
                info["terminal_observation"] = obs.get(a, self._zero_obs)
                info["TimeLimit.truncated"] = bool(trunc.get(a, False) and not term.get(a, False))
                info["episode"] = {"r": float(self._ret[i]), "l": int(self._len[i]), "t": time.time() - self._t0}
            out_infos.append(info)
        if not self.env.agents:  # whole env finished: auto-reset
            obs, reset_infos = self.reset(None, None)
            for info, r_info in zip(out_infos, reset_infos):
                info["reset_info"] = r_info
            return obs, rewards, dones, out_infos
        return self._stack(obs), rewards, dones, out_infos

    def render(self):
        return self.env.render()

    def get_attr(self, name: str):
        return getattr(self.env, name)

    def set_attr(self, name: str, value: Any):
        setattr(self.env, name, value)

    def env_method(self, name: str, args, kwargs):
        return getattr(self.env, name)(*args, **kwargs)

    def close(self):
        self.env.close()

    def _stack(self, obs: dict) -> np.ndarray:
        return np.stack([np.asarray(obs.get(a, self._zero_obs)) for a in self.agents])


def _worker(remote, parent_remote, env_fn: EnvFactory) -> None:
    parent_remote.close()
    runner = None
    try:
        runner = _EnvRunner(env_fn)
        remote.send(("ok", None))
        while True:
            cmd, data = remote.recv()
            if cmd == "close":
                runner.close()
                remote.send(("ok", None))
                break
            try:
                remote.send(("ok", getattr(runner, cmd)(*data)))
            except Exception as exc:  # report, keep serving (the env may still be reset or closed)
                remote.send(("error", (type(exc).__name__, str(exc), traceback.format_exc())))
    except (EOFError, KeyboardInterrupt):
        pass
    except Exception as exc:
        try:
            remote.send(("error", (type(exc).__name__, str(exc), traceback.format_exc())))
        except Exception:
            pass
    finally:
        if runner is not None:
            try:
                runner.close()
            except Exception:
                pass
        remote.close()


class WorkerError(RuntimeError):
    """An env raised inside a worker process; the message carries the worker's traceback."""


class _LocalHandle:
    def __init__(self, env_fn: EnvFactory):
        self.runner = _EnvRunner(env_fn)
        self._result: Any = None

    def send(self, cmd: str, *data):
        self._result = getattr(self.runner, cmd)(*data)

    def recv(self):
        return self._result

    def close(self):
        self.runner.close()


class _RemoteHandle:
    def __init__(self, env_fn: EnvFactory, ctx, index: int):
        self.index = index
        self.remote, work_remote = ctx.Pipe()
        self.process = ctx.Process(target=_worker, args=(work_remote, self.remote, env_fn), daemon=True)
        self.process.start()
        work_remote.close()
        self.recv()  # construction result

    def send(self, cmd: str, *data):
        self.remote.send((cmd, data))

    def recv(self):
        try:
            status, payload = self.remote.recv()
        except EOFError:
            self.process.join(timeout=2)
            raise WorkerError(f"worker {self.index} died (exit code {self.process.exitcode})") from None
        if status == "error":
            name, msg, tb = payload
            raise WorkerError(f"worker {self.index}: {name}: {msg}\n--- worker traceback ---\n{tb}")
        return payload

    def close(self):
        try:
            if self.process.is_alive():
                self.remote.send(("close", ()))
                self.remote.recv()
        except (EOFError, BrokenPipeError, OSError):
            pass
        self.process.join(timeout=10)
        if self.process.is_alive():
            self.process.terminate()
            self.process.join(timeout=5)
        self.remote.close()


class ParallelVecEnv(VecEnv):
    """Vectorise ``len(env_fns)`` copies of a ParallelEnv into ``Σ agents`` SB3 slots.

    Args:
        env_fns: zero-argument callables building one env each (picklable for subprocesses).
        subprocess: run each env copy in its own worker process.
        start_method: multiprocessing start method for workers (default ``"forkserver"``,
            which keeps a libsumo already loaded in the parent out of the workers).

    Slot order: env 0's agents in ``possible_agents`` order, then env 1's, …;
    :attr:`slot_agents` names them. ``seed(s)`` makes env i reset with seed ``s + i``.
    """

    def __init__(self, env_fns: Sequence[EnvFactory], subprocess: bool = False, start_method: str | None = None):
        if not env_fns:
            raise ValueError("ParallelVecEnv needs at least one env factory")
        self._handles: list[_LocalHandle | _RemoteHandle] = []
        self.closed = False
        try:
            if subprocess:
                ctx = mp.get_context(start_method or "forkserver")
                self._handles = [_RemoteHandle(fn, ctx, i) for i, fn in enumerate(env_fns)]
            else:
                self._handles = [_LocalHandle(fn) for fn in env_fns]
            for h in self._handles:
                h.send("spaces")
            specs = [h.recv() for h in self._handles]
        except BaseException:
            self.close()
            raise
        obs_space, act_space = specs[0][0][0]
        self.slot_agents: list[tuple[int, str]] = []
        self._env_slices: list[slice] = []
        for e, (agent_spaces, _) in enumerate(specs):
            start = len(self.slot_agents)
            for (o, a), name in zip(agent_spaces, range(len(agent_spaces))):
                if o != obs_space or a != act_space:
                    self.close()
                    raise ValueError(
                        "parameter sharing needs every agent to have the same spaces; "
                        f"env {e} agent #{name} has {o} / {a}, expected {obs_space} / {act_space} "
                        "(pad them, e.g. with SuperSuit's pad_observations_v0 / pad_action_space_v0)"
                    )
            self._env_slices.append(slice(start, start + len(agent_spaces)))
            self.slot_agents.extend((e, f"slot{k}") for k in range(len(agent_spaces)))
        self._render_mode = specs[0][1]
        for h in self._handles:
            h.send("get_attr", "possible_agents")
        for e, h in enumerate(self._handles):
            for k, agent in enumerate(h.recv()):
                self.slot_agents[self._env_slices[e].start + k] = (e, agent)
        self.n_env_copies = len(self._handles)
        self._actions: np.ndarray | None = None
        super().__init__(len(self.slot_agents), obs_space, act_space)

    # SB3 VecEnv API -----------------------------------------------------------
    def seed(self, seed: int | None = None) -> list[int | None]:
        if seed is None:
            seed = int(np.random.randint(0, np.iinfo(np.uint32).max, dtype=np.uint32))
        self._env_seeds = [seed + i for i in range(self.n_env_copies)]
        return list(self._env_seeds)

    def reset(self) -> np.ndarray:
        seeds = getattr(self, "_env_seeds", None) or [None] * self.n_env_copies
        for e, h in enumerate(self._handles):
            opts = self._options[self._env_slices[e].start] or None
            h.send("reset", seeds[e], opts)
        results = [h.recv() for h in self._handles]
        self._env_seeds = None
        self._reset_options()
        obs = []
        for e, (o, infos) in enumerate(results):
            obs.append(o)
            for k, info in enumerate(infos):
                self.reset_infos[self._env_slices[e].start + k] = info
        return np.concatenate(obs)

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self):
        assert self._actions is not None, "step_async must come first"
        for e, h in enumerate(self._handles):
            h.send("step", list(self._actions[self._env_slices[e]]))
        results = [h.recv() for h in self._handles]
        obs = np.concatenate([r[0] for r in results])
        rewards = np.concatenate([r[1] for r in results])
        dones = np.concatenate([r[2] for r in results])
        infos: list[dict] = []
        for e, r in enumerate(results):
            for k, info in enumerate(r[3]):
                info["agent"] = self.slot_agents[self._env_slices[e].start + k][1]
                info["env_index"] = e
                infos.append(info)
        self._actions = None
        return obs, rewards, dones, infos

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        for h in self._handles:
            try:
                h.close()
            except Exception:
                pass

    def get_images(self) -> Sequence[np.ndarray | None]:
        for h in self._handles:
            h.send("render")
        return [h.recv() for h in self._handles]

    def _env_indices(self, indices) -> list[int]:
        slots = self._get_indices(indices)
        return [self.slot_agents[s][0] for s in slots]

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        if attr_name == "render_mode" and not hasattr(self, "num_envs"):
            return [self._render_mode] * len(self.slot_agents)
        envs = self._env_indices(indices)
        for e in sorted(set(envs)):
            self._handles[e].send("get_attr", attr_name)
        values = {e: self._handles[e].recv() for e in sorted(set(envs))}
        return [values[e] for e in envs]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        for e in sorted(set(self._env_indices(indices))):
            self._handles[e].send("set_attr", attr_name, value)
            self._handles[e].recv()

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        envs = self._env_indices(indices)
        out = {}
        for e in sorted(set(envs)):
            self._handles[e].send("env_method", method_name, method_args, method_kwargs)
            out[e] = self._handles[e].recv()
        return [out[e] for e in envs]

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def _get_indices(self, indices):
        if indices is None:
            return range(len(self.slot_agents))
        if isinstance(indices, int):
            return [indices]
        return indices
