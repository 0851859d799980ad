"""Compliance check for a user's own PettingZoo env: ``forl_ma.testing.check_env`` / ``forl-ma check``.

It runs, on the raw env and on the FoRL-wrapped env, PettingZoo's parallel API test, its AEC
API test (through ``parallel_to_aec``) and a seed test, and then the FoRL invariants on a
random rollout, recomputed here independently of :mod:`forl_ma.forl`:

- augmented spaces: ``Discrete(n)`` → ``MultiDiscrete([n]*L)`` (eq. 5), ``Box(d)`` → L tiles
  of its bounds (eq. 6); observation = flattened env observation ⊕ (L−1) feedback slots (eq. 7);
- feedback all zeros after reset, and the previous step's L−1 forecasts afterwards (eq. 7);
- the executed element A_t (element 0 of the announcement, eq. 4) is what reaches the env, and
  ``infos[agent]["forecast"]`` is the announcement;
- ``infos[agent]["r_pred"]`` equals eq. 8 recomputed from the announcements in the infos, the
  reward is r_env + r_pred, ``infos[agent]["r_env"]`` is the env's reward;
- agents not chosen pass through unchanged (spaces, actions, observations, rewards, infos);
- an env's ``action_mask`` (n,) becomes the per-slot mask tuple (mask, ones, …, ones).

The seed test builds two envs and compares seeded rollouts. Envs that run SUMO through libsumo
hold one simulation per process, so for them the two envs are built in two separate processes
(this needs a picklable factory or an env spec); other envs are compared in-process
(PettingZoo's ``parallel_seed_test``). Given an env instance rather than a factory, the seed
test resets that one env twice with the same seed.

Command line (wired in as ``forl-ma check``): :func:`add_check_parser` + :func:`run_check`, or
``python -m forl_ma.testing ENV_SPEC``.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import contextlib
import functools
import io
import math
import multiprocessing
import pickle
import sys
import traceback
import warnings
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils.env_checker import data_equivalence
from pettingzoo import AECEnv, ParallelEnv
from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test
from pettingzoo.utils import aec_to_parallel, parallel_to_aec
from pettingzoo.utils.wrappers import BaseParallelWrapper

from forl_ma.envs.registry import env_factory, make_parallel_env
from forl_ma.forl import FoRLWrapper
from forl_ma.utils.cli_args import json_object

__all__ = ["CheckReport", "CheckResult", "add_check_parser", "check_env", "main", "resolve_env_spec", "run_check"]

EnvFactory = Callable[[], ParallelEnv]


@dataclass(frozen=True)
class CheckResult:
    """One row of the check table.

    Attributes:
        name: what was checked, e.g. ``"forl: r_pred = eq. 8"``.
        status: ``"pass"``, ``"fail"`` or ``"skip"``.
        reason: why it failed or was skipped (empty when it passed).
    """

    name: str
    status: str
    reason: str = ""

    @property
    def passed(self) -> bool:
        return self.status != "fail"


class CheckReport(list):
    """The results of :func:`check_env`: a list of :class:`CheckResult` with a table view."""

    @property
    def ok(self) -> bool:
        """True when no check failed (skipped checks do not fail)."""
        return all(r.passed for r in self)

    @property
    def failures(self) -> list[CheckResult]:
        return [r for r in self if r.status == "fail"]

    def status(self, name: str) -> str:
        """The status of the check called ``name``.

        Raises:
            KeyError: when no check has that name.
        """
        for r in self:
            if r.name == name:
                return r.status
        raise KeyError(f"no check named {name!r}; checks: {[r.name for r in self]}")

    def format_table(self) -> str:
        """A fixed-width pass/fail table, one line per check, the reason beside each failure."""
        width = max((len(r.name) for r in self), default=10)
        lines = [f"{'check':<{width}}  result  reason", "-" * (width + 16)]
        lines += [f"{r.name:<{width}}  {r.status.upper():<6}  {r.reason}".rstrip() for r in self]
        n_fail = len(self.failures)
        lines.append(f"{len(self)} checks, {n_fail} failed" + ("" if n_fail else ": the env is FoRL-compliant"))
        return "\n".join(lines)


# ---------------------------------------------------------------------- env specs
def resolve_env_spec(spec: str, env_kwargs: dict | None = None) -> EnvFactory:
    """A picklable zero-argument factory for an env spec (an env reference as
    :func:`forl_ma.envs.registry.make_parallel_env` takes it: a registered name, a
    PettingZoo-style module ``package.module`` or ``package.module:factory``).

    Raises:
        ValueError: when the spec names nothing importable, naming the spec.
    """
    env_factory(spec)  # fails now, naming the spec, rather than inside the first check
    return functools.partial(make_parallel_env, spec, **dict(env_kwargs or {}))


@dataclass(frozen=True)
class _Wrapped:
    """Picklable factory: ``wrapper(factory(), **options)``."""

    factory: EnvFactory
    wrapper: Callable[..., ParallelEnv]
    options: tuple[tuple[str, Any], ...]

    def __call__(self) -> ParallelEnv:
        return self.wrapper(self.factory(), **dict(self.options))


class _Tap(BaseParallelWrapper):
    """Records what the raw env received and returned, under the wrapper being checked."""

    def reset(self, seed: int | None = None, options: dict | None = None):
        self.last = self.env.reset(seed=seed, options=options)
        return self.last

    def step(self, actions: dict[str, Any]):
        self.received = {a: np.copy(v) if isinstance(v, np.ndarray) else v for a, v in actions.items()}
        self.last = self.env.step(actions)
        return self.last


# ---------------------------------------------------------------------- the check
def check_env(
    env_or_factory: ParallelEnv | EnvFactory | str,
    agents: Sequence[str] | None = None,
    horizon: int = 3,
    kappa: float = 0.1,
    beta: float = 0.5,
    cycles: int = 50,
    seed: int = 42,
    wrapper: Callable[..., ParallelEnv] = FoRLWrapper,
    seed_test: str = "auto",
    env_kwargs: dict | None = None,
) -> CheckReport:
    """Check that an env works with PettingZoo's tests and the FoRL wrapper's invariants.

    Args:
        env_or_factory: a ParallelEnv, a zero-argument callable building one (preferred: each
            check gets a fresh env), or an env spec string (see :func:`resolve_env_spec`).
        agents: the FoRL agents; default all. With the default and ≥ 2 agents, a second
            rollout equips only the first agent to check that the others pass through.
        horizon: L ≥ 2 of the FoRL wrapper [steps] (L = 1 has no forecasts to check).
        kappa: κ > 0 of eq. 8 (so r_pred is exercised).
        beta: β ∈ (0, 1] of eq. 8.
        cycles: steps per API test and per invariant rollout.
        seed: reset seed of the seed test and the rollouts.
        wrapper: the FoRL wrapper class (or factory ``wrapper(env, horizon=, kappa=, beta=,
            agents=)``); a subclass of :class:`~forl_ma.forl.FoRLWrapper` is checked the same way.
        seed_test: ``"auto"`` (separate processes for libsumo envs), ``"process"``,
            ``"in_process"`` or ``"off"``.
        env_kwargs: keyword arguments when ``env_or_factory`` is an env spec string.
    Returns:
        a :class:`CheckReport`: one :class:`CheckResult` per check, in the order run.
    Raises:
        ValueError: for an invalid ``horizon``, ``kappa``, ``beta``, ``cycles`` or ``seed_test``.
        TypeError: when ``env_or_factory`` is neither an env, a callable nor a string.
    """
    if isinstance(horizon, bool) or not isinstance(horizon, int) or horizon < 2:
        raise ValueError(f"horizon must be an integer ≥ 2 (L = 1 announces nothing), got {horizon!r}")
    if not (isinstance(kappa, (int, float)) and math.isfinite(kappa) and kappa > 0):
        raise ValueError(f"kappa must be a finite number > 0 so that eq. 8 is checked, got {kappa!r}")
    if not (isinstance(beta, (int, float)) and 0 < beta <= 1):
        raise ValueError(f"beta must be in (0, 1], got {beta!r}")
    if isinstance(cycles, bool) or not isinstance(cycles, int) or cycles < 1:
        raise ValueError(f"cycles must be an integer ≥ 1, got {cycles!r}")
    if seed_test not in ("auto", "process", "in_process", "off"):
        raise ValueError(f"seed_test must be 'auto', 'process', 'in_process' or 'off', got {seed_test!r}")

    if isinstance(env_or_factory, str):
        factory: EnvFactory | None = resolve_env_spec(env_or_factory, env_kwargs)
        instance = None
    elif isinstance(env_or_factory, AECEnv):
        factory, instance = None, aec_to_parallel(env_or_factory)
    elif isinstance(env_or_factory, ParallelEnv):
        factory, instance = None, env_or_factory
    elif callable(env_or_factory):
        factory, instance = env_or_factory, None
    else:
        raise TypeError(f"check_env needs a ParallelEnv, a factory or an env spec, got {type(env_or_factory).__name__}")

    report = CheckReport()
    make = _maker(factory, instance)
    with make() as env:
        possible = list(env.possible_agents)
    chosen = possible if agents is None else list(agents)
    options = (("horizon", horizon), ("kappa", float(kappa)), ("beta", float(beta)), ("agents", tuple(chosen)))

    for label, wrap in (("raw", None), ("forl", _Wrapped(factory or _same(instance), wrapper, options))):
        make_variant = make if wrap is None else _maker(wrap if factory else None, None if factory else wrap())
        if wrap is not None:
            res = _run("forl: wrap the env", _build_wrapped, wrap, factory is not None)
            report.append(res)
            if res.status == "fail":
                return report
        report.append(_run(f"{label}: parallel_api_test", _with, make_variant, _parallel_api, cycles))
        report.append(_run(f"{label}: AEC api_test", _with, make_variant, _aec_api, cycles))
        report.append(
            _seed_check(f"{label}: seed test", factory and (wrap or factory), make_variant, seed_test, cycles, seed)
        )

    rows = _invariant_rollout(make, wrapper, chosen, horizon, float(kappa), float(beta), cycles, seed)
    if agents is None and len(possible) >= 2:
        passthrough = _invariant_rollout(make, wrapper, possible[:1], horizon, float(kappa), float(beta), cycles, seed)
        rows[PASSTHROUGH] = passthrough[PASSTHROUGH]
        if passthrough[ROLLOUT][0] == "fail" and rows[ROLLOUT][0] == "pass":
            rows[ROLLOUT] = ("fail", f"with only {possible[0]!r} chosen: {passthrough[ROLLOUT][1]}")
    report.extend(CheckResult(name, *value) for name, value in rows.items())
    return report


def _parallel_api(env: ParallelEnv, cycles: int) -> None:
    parallel_api_test(env, num_cycles=cycles)


def _aec_api(env: ParallelEnv, cycles: int) -> None:
    api_test(parallel_to_aec(env), num_cycles=cycles)


def _same(instance: Any) -> EnvFactory:
    return lambda: instance


def _maker(factory: EnvFactory | None, instance: ParallelEnv | None) -> Callable[[], contextlib.AbstractContextManager]:
    """A context manager per env use: a fresh env from ``factory`` (closed after) or ``instance``."""

    @contextlib.contextmanager
    def make() -> Iterator[ParallelEnv]:
        if factory is None:
            yield instance
            return
        env = factory()
        try:
            yield env
        finally:
            _close(env)

    return make


def _with(make: Callable[[], contextlib.AbstractContextManager], fn: Callable[..., None], *args: Any) -> None:
    with make() as env:
        fn(env, *args)


def _close(env: Any) -> None:
    with contextlib.suppress(Exception):
        env.close()


def _build_wrapped(wrap: _Wrapped, fresh: bool) -> None:
    env = wrap()
    if fresh:  # built from a factory: ours to close
        _close(env)


def _run(name: str, fn: Callable[..., Any], *args: Any) -> CheckResult:
    """Run ``fn(*args)`` quietly (PettingZoo's tests print and warn); a raised error is the reason."""
    try:
        with contextlib.redirect_stdout(io.StringIO()), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            fn(*args)
    except Exception as exc:  # every failure of a user's env is a row of the table
        return CheckResult(name, "fail", _reason(exc))
    return CheckResult(name, "pass")


def _reason(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
    if not text:  # a bare assert: show the failing line
        frames = traceback.extract_tb(exc.__traceback__)
        if frames:
            last = frames[-1]
            text = f"{last.line} ({last.filename.rsplit('/', 1)[-1]}:{last.lineno})"
    return f"{type(exc).__name__}: {text}"[:300]


# ---------------------------------------------------------------------- seed test
def _seed_check(
    name: str, factory: EnvFactory | None, make: Callable, mode: str, cycles: int, seed: int
) -> CheckResult:
    if mode == "off":
        return CheckResult(name, "skip", "seed_test='off'")
    if factory is None:

        def same_env_twice() -> None:
            with make() as env:
                first = _seeded_rollout(env, cycles, seed)
                second = _seeded_rollout(env, cycles, seed)
            _compare_rollouts(first, second)

        res = _run(name, same_env_twice)
        return (
            res
            if res.status == "fail"
            else CheckResult(name, "pass", "one instance reset twice (pass a factory to compare two envs)")
        )
    if mode == "auto":
        with make() as env:
            env.reset(seed=seed)
            mode = "process" if _uses_libsumo(env) else "in_process"
    if mode == "in_process":
        return _run(name, lambda: parallel_seed_test(factory, num_cycles=cycles))
    try:
        pickle.dumps(factory)
    except Exception as exc:
        return CheckResult(name, "skip", f"two processes needed (libsumo), but the factory cannot be pickled: {exc}")

    def two_processes() -> None:
        ctx = multiprocessing.get_context("spawn")
        with concurrent.futures.ProcessPoolExecutor(max_workers=2, mp_context=ctx) as pool:
            first, second = pool.map(_rollout_in_new_env, [factory, factory], [cycles] * 2, [seed] * 2)
        _compare_rollouts(first, second)

    res = _run(name, two_processes)
    return res if res.status == "fail" else CheckResult(name, "pass", "two envs in two processes")


def _rollout_in_new_env(factory: EnvFactory, cycles: int, seed: int) -> list:
    env = factory()
    try:
        return _seeded_rollout(env, cycles, seed)
    finally:
        _close(env)


def _seeded_rollout(env: ParallelEnv, cycles: int, seed: int) -> list:
    """Reset with ``seed``, sample actions from spaces seeded ``seed + i`` (respecting masks)."""
    obs, infos = env.reset(seed=seed)
    record: list = [("reset", obs, infos)]
    for i, agent in enumerate(env.possible_agents):
        env.action_space(agent).seed(seed + i)
    for _ in range(cycles):
        if not env.agents:
            break
        actions = {a: _sample(env.action_space(a), infos.get(a)) for a in env.agents}
        obs, rew, term, trunc, infos = env.step(actions)
        record.append((actions, obs, rew, term, trunc, infos))
    return record


def _compare_rollouts(first: list, second: list) -> None:
    what = ("actions", "observations", "rewards", "terminations", "truncations", "infos")
    for t, (a, b) in enumerate(zip(first, second)):
        for k, (x, y) in enumerate(zip(a, b)):
            if not data_equivalence(x, y):
                label = ("", "observations after reset", "infos after reset")[k] if t == 0 else what[k]
                raise AssertionError(f"same seed, different {label} at step {t}")
    if len(first) != len(second):
        raise AssertionError(f"same seed, episodes of different length ({len(first) - 1} vs {len(second) - 1} steps)")


def _uses_libsumo(env: Any) -> bool:
    """True when the env (or anything it holds, three levels deep) uses the libsumo module."""
    libsumo = sys.modules.get("libsumo")
    if libsumo is None:
        return False
    seen: set[int] = set()
    frontier = [getattr(env, "unwrapped", env), env]
    for _ in range(4):
        nxt = []
        for obj in frontier:
            if obj is libsumo or getattr(obj, "backend", None) == "libsumo":
                return True
            if id(obj) in seen or not hasattr(obj, "__dict__") or isinstance(obj, type(sys)):
                continue
            seen.add(id(obj))
            nxt.extend(vars(obj).values())
        frontier = nxt
    return False


def _sample(space: spaces.Space, info: dict | None) -> Any:
    mask = (info or {}).get("action_mask")
    return space.sample(mask=mask) if mask is not None else space.sample()


# ---------------------------------------------------------------------- FoRL invariants
ROLLOUT = "forl: random rollout runs"
SPACES = "forl: augmented spaces (eq. 4–7)"
FEEDBACK_RESET = "forl: feedback zeros after reset (eq. 7)"
FEEDBACK_STEP = "forl: feedback = previous forecasts (eq. 7)"
EXECUTED = "forl: A_t executed, forecast in infos"
RPRED = "forl: r_pred = eq. 8, r* = r_env + r_pred"
PASSTHROUGH = "forl: unchosen agents pass through"
MASKS = "forl: env masks → per-slot masks"


class _Violations:
    """The first violation per invariant, and which invariants could be checked at all."""

    def __init__(self) -> None:
        self.first: dict[str, str] = {}
        self.seen: set[str] = set()

    def check(self, name: str, ok: bool, message: Callable[..., str]) -> None:
        self.seen.add(name)
        if not ok and name not in self.first:
            self.first[name] = message()

    def rows(self, skipped: dict[str, str]) -> dict[str, tuple[str, str]]:
        out = {}
        for name in (SPACES, FEEDBACK_RESET, FEEDBACK_STEP, EXECUTED, RPRED, PASSTHROUGH, MASKS):
            if name in self.first:
                out[name] = ("fail", self.first[name])
            elif name in self.seen:
                out[name] = ("pass", "")
            else:
                out[name] = ("skip", skipped.get(name, "not reached"))
        return out


def _invariant_rollout(
    make: Callable,
    wrapper: Callable[..., ParallelEnv],
    chosen: list[str],
    horizon: int,
    kappa: float,
    beta: float,
    cycles: int,
    seed: int,
) -> dict[str, tuple[str, str]]:
    v = _Violations()
    skipped = {MASKS: "the env gives no action_mask", PASSTHROUGH: "every agent is a FoRL agent"}
    try:
        with make() as raw:
            tap = _Tap(raw)
            env = wrapper(tap, horizon=horizon, kappa=kappa, beta=beta, agents=tuple(chosen))
            prims = {a: raw.action_space(a) for a in chosen}
            others = [a for a in raw.possible_agents if a not in chosen]
            _check_spaces(v, env, raw, chosen, others, horizon)
            history: dict[str, list[np.ndarray]] = {a: [] for a in chosen}
            obs, infos = env.reset(seed=seed)
            raw_obs, raw_infos = tap.last
            _check_observations(v, FEEDBACK_RESET, raw, chosen, prims, horizon, obs, raw_obs, {})
            _check_masks(v, chosen, horizon, infos, raw_infos, prims)
            _check_passthrough(v, others, (obs, infos), (raw_obs, raw_infos))
            for i, agent in enumerate(raw.possible_agents):
                env.action_space(agent).seed(seed + i)
            episode = 0
            for _ in range(cycles):
                if not env.agents:
                    episode += 1
                    history = {a: [] for a in chosen}
                    obs, infos = env.reset(seed=seed + episode)
                    continue
                actions = {a: _sample(env.action_space(a), infos.get(a)) for a in env.agents}
                obs, rew, term, trunc, infos = env.step(actions)
                raw_obs, raw_rew, raw_term, raw_trunc, raw_infos = tap.last
                previous = {}
                for a in chosen:
                    if a not in actions:
                        continue
                    announced: np.ndarray = np.asarray(actions[a]).reshape(horizon, -1)
                    if isinstance(prims[a], spaces.Discrete):
                        announced = announced.reshape(horizon)
                    _check_step(
                        v,
                        a,
                        prims[a],
                        horizon,
                        kappa,
                        beta,
                        announced,
                        tap.received.get(a),
                        infos.get(a, {}),
                        rew.get(a),
                        raw_rew.get(a, 0.0),
                        history[a],
                    )
                    history[a].append(np.asarray(infos.get(a, {}).get("forecast", announced)))
                    previous[a] = announced[1:]
                _check_observations(
                    v, FEEDBACK_STEP, raw, [a for a in previous], prims, horizon, obs, raw_obs, previous
                )
                _check_masks(v, chosen, horizon, infos, raw_infos, prims)
                v.check(
                    PASSTHROUGH,
                    data_equivalence(term, raw_term) and data_equivalence(trunc, raw_trunc),
                    lambda: "terminations/truncations differ from the env's",
                )
                for a in others:
                    if a in actions:
                        v.check(
                            PASSTHROUGH,
                            data_equivalence(tap.received.get(a), actions[a]),
                            lambda a=a, given=actions[a]: (
                                f"agent {a!r}: the env received {tap.received.get(a)!r}, not the action given {given!r}"
                            ),
                        )
                _check_passthrough(v, others, (obs, infos, rew), (raw_obs, raw_infos, raw_rew))
    except Exception as exc:  # a wrapper or env that raises on a valid random action
        return {ROLLOUT: ("fail", _reason(exc)), **v.rows(skipped)}
    return {ROLLOUT: ("pass", ""), **v.rows(skipped)}


def _check_spaces(
    v: _Violations, env: ParallelEnv, raw: ParallelEnv, chosen: list[str], others: list[str], horizon: int
) -> None:
    for a in chosen:
        prim: Any = raw.action_space(a)
        got: Any = env.action_space(a)
        if isinstance(prim, spaces.Discrete):
            want: Any = spaces.MultiDiscrete([int(prim.n)] * horizon)
            ok = isinstance(got, spaces.MultiDiscrete) and np.array_equal(got.nvec, want.nvec)
            size = int(prim.n)
            fb_low: Any = 0.0
            fb_high: Any = 1.0
        else:
            want = spaces.Box(np.tile(prim.low, horizon), np.tile(prim.high, horizon), dtype=prim.dtype)
            ok = (
                isinstance(got, spaces.Box)
                and got.shape == want.shape
                and np.array_equal(got.low, want.low)
                and np.array_equal(got.high, want.high)
            )
            size = int(prim.shape[0])
            fb_low = np.tile(np.minimum(prim.low, 0.0), horizon - 1)
            fb_high = np.tile(np.maximum(prim.high, 0.0), horizon - 1)
        v.check(SPACES, ok, lambda a=a, got=got, want=want: f"agent {a!r}: action space {got}, eq. 5/6 gives {want}")
        flat: Any = spaces.flatten_space(raw.observation_space(a))
        k = (horizon - 1) * size
        obs_space: Any = env.observation_space(a)
        low = np.concatenate([flat.low, np.broadcast_to(fb_low, (k,))])
        high = np.concatenate([flat.high, np.broadcast_to(fb_high, (k,))])
        ok = (
            isinstance(obs_space, spaces.Box)
            and obs_space.shape == (flat.shape[0] + k,)
            and np.allclose(obs_space.low, low)
            and np.allclose(obs_space.high, high)
        )
        v.check(
            SPACES,
            ok,
            lambda a=a, s=obs_space, n=flat.shape[0] + k: (
                f"agent {a!r}: observation space {s}, eq. 7 gives a Box of {n} entries"
            ),
        )
    for a in others:
        v.check(
            PASSTHROUGH,
            env.action_space(a) == raw.action_space(a) and env.observation_space(a) == raw.observation_space(a),
            lambda a=a: f"agent {a!r}: spaces changed although it is not a FoRL agent",
        )


def _feedback(prim: Any, horizon: int, forecasts: np.ndarray | None) -> np.ndarray:
    """Eq. 7's feedback part, written out: one-hot per slot (discrete) or raw values (Box)."""
    if isinstance(prim, spaces.Discrete):
        n = int(prim.n)
        out = np.zeros((horizon - 1) * n)
        if forecasts is not None:
            for k, f in enumerate(np.asarray(forecasts).reshape(-1)):
                out[k * n + int(f)] = 1.0
        return out
    d = int(prim.shape[0])
    return np.zeros((horizon - 1) * d) if forecasts is None else np.asarray(forecasts, dtype=np.float64).reshape(-1)


def _check_observations(
    v: _Violations,
    name: str,
    raw: ParallelEnv,
    agents: list[str],
    prims: dict,
    horizon: int,
    obs: dict,
    raw_obs: dict,
    previous: dict,
) -> None:
    for a in agents:
        if a not in obs or a not in raw_obs:
            continue
        got = np.asarray(obs[a], dtype=np.float64).reshape(-1)
        env_part = np.asarray(spaces.flatten(raw.observation_space(a), raw_obs[a]), dtype=np.float64)
        want = np.concatenate([env_part, _feedback(prims[a], horizon, previous.get(a))])
        ok = got.shape == want.shape and np.allclose(got, want, rtol=1e-6, atol=1e-6)
        v.check(
            name,
            ok,
            lambda a=a, got=got, want=want: (
                f"agent {a!r}: observation {_short(got)}, expected env obs ⊕ feedback {_short(want)}"
            ),
        )


def _check_step(
    v: _Violations,
    agent: str,
    prim: spaces.Space,
    horizon: int,
    kappa: float,
    beta: float,
    announced: np.ndarray,
    received: Any,
    info: dict,
    reward: Any,
    raw_reward: float,
    history: list[np.ndarray],
) -> None:
    discrete = isinstance(prim, spaces.Discrete)
    executed = announced[0]
    ok = received is not None and (
        int(np.asarray(received).reshape(-1)[0]) == int(executed) and np.asarray(received).size == 1
        if discrete
        else np.allclose(np.asarray(received, dtype=np.float64), executed)
    )
    v.check(
        EXECUTED,
        ok,
        lambda: (
            f"agent {agent!r}: announced {announced.tolist()}, the env received {received!r} "
            "(element 0 must be executed)"
        ),
    )
    forecast = info.get("forecast")
    v.check(
        EXECUTED,
        forecast is not None and np.array_equal(np.asarray(forecast).reshape(announced.shape), announced),
        lambda: f"agent {agent!r}: infos['forecast'] = {forecast!r}, announced {announced.tolist()}",
    )
    # eq. 8 from the announcements in the infos: r_pred_t = −Σ_k κ β^{k−1} mismatch(Â^{(k)}_{t−k}, A_t)
    a_t = np.asarray(forecast if forecast is not None else announced).reshape(announced.shape)[0]
    expected = 0.0
    for k in range(1, min(horizon - 1, len(history)) + 1):
        made = history[-k].reshape(announced.shape)[k]
        m = (
            float(made != a_t)
            if discrete
            else float(np.linalg.norm(np.asarray(made, np.float64) - np.asarray(a_t, np.float64)))
        )
        expected -= kappa * beta ** (k - 1) * m
    r_pred = info.get("r_pred")
    v.check(
        RPRED,
        r_pred is not None and math.isclose(float(r_pred), expected, rel_tol=1e-6, abs_tol=1e-6),
        lambda: f"agent {agent!r}: infos['r_pred'] = {r_pred!r}, eq. 8 gives {expected:.6g}",
    )
    r_env = info.get("r_env")
    v.check(
        RPRED,
        r_env is not None and math.isclose(float(r_env), float(raw_reward), rel_tol=1e-9, abs_tol=1e-9),
        lambda: f"agent {agent!r}: infos['r_env'] = {r_env!r}, the env's reward is {raw_reward!r}",
    )
    v.check(
        RPRED,
        reward is not None and math.isclose(float(reward), float(raw_reward) + expected, rel_tol=1e-6, abs_tol=1e-6),
        lambda: f"agent {agent!r}: reward {reward!r}, r_env + r_pred = {float(raw_reward) + expected:.6g}",
    )


def _check_masks(v: _Violations, agents: list[str], horizon: int, infos: dict, raw_infos: dict, prims: dict) -> None:
    for a in agents:
        raw_mask = (raw_infos.get(a) or {}).get("action_mask")
        if raw_mask is None or not isinstance(prims[a], spaces.Discrete):
            continue
        got = (infos.get(a) or {}).get("action_mask")
        n = int(prims[a].n)
        ok = (
            isinstance(got, tuple)
            and len(got) == horizon
            and np.array_equal(np.asarray(got[0]), raw_mask)
            and all(np.array_equal(np.asarray(m), np.ones(n)) for m in got[1:])
        )
        v.check(
            MASKS,
            ok,
            lambda a=a, got=got, raw_mask=raw_mask: (
                f"agent {a!r}: env mask {np.asarray(raw_mask).tolist()}"
                f" became {got!r}; expected (mask, ones × {horizon - 1})"
            ),
        )


def _check_passthrough(v: _Violations, others: list[str], got: tuple, want: tuple) -> None:
    names = ("observation", "infos", "reward")
    for a in others:
        for name, g, w in zip(names, got, want):
            if a in w or a in g:
                v.check(
                    PASSTHROUGH,
                    data_equivalence(g.get(a), w.get(a)),
                    lambda a=a, name=name, g=g, w=w: (
                        f"agent {a!r}: {name} {_short(g.get(a))} differs from the env's {_short(w.get(a))}"
                    ),
                )


def _short(x: Any) -> str:
    text = np.array2string(x, precision=3, threshold=8) if isinstance(x, np.ndarray) else repr(x)
    return text if len(text) <= 80 else text[:77] + "..."


# ---------------------------------------------------------------------- command line
def add_check_parser(subparsers: Any, parents: Sequence[argparse.ArgumentParser] = ()) -> argparse.ArgumentParser:
    """Add the ``check`` sub-command to a ``forl-ma`` argparse sub-parser collection."""
    p = subparsers.add_parser(
        "check",
        parents=list(parents),
        help="check that an env passes PettingZoo's tests and the FoRL invariants",
        description="Run PettingZoo's parallel and AEC API tests and a seed test on ENV_SPEC, raw and "
        "FoRL-wrapped, and the FoRL invariants; exits 1 when any check fails.",
    )
    _add_check_arguments(p)
    p.set_defaults(func=run_check)
    return p


def _add_check_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("env", metavar="ENV_SPEC", help="registered name, package.module or package.module:factory")
    p.add_argument("--env-kwargs", type=json_object, default={}, help="JSON object of env options")
    p.add_argument("--agents", nargs="+", default=None, help="FoRL agents (default: all)")
    p.add_argument("--horizon", type=int, default=3, help="FoRL horizon L ≥ 2 [steps]")
    p.add_argument("--kappa", type=float, default=0.1, help="κ of eq. 8 (> 0)")
    p.add_argument("--beta", type=float, default=0.5, help="β of eq. 8")
    p.add_argument("--cycles", type=int, default=50, help="steps per test and rollout")
    p.add_argument("--seed", type=int, default=42)
    p.add_argument("--seed-test", choices=("auto", "process", "in_process", "off"), default="auto")


def run_check(args: argparse.Namespace) -> int:
    """Run :func:`check_env` for parsed ``args``; print the table; 0 when every check passed, else 1."""
    report = check_env(
        args.env,
        agents=args.agents,
        horizon=args.horizon,
        kappa=args.kappa,
        beta=args.beta,
        cycles=args.cycles,
        seed=args.seed,
        seed_test=args.seed_test,
        env_kwargs=args.env_kwargs,
    )
    print(report.format_table())
    return 0 if report.ok else 1


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m forl_ma.testing ENV_SPEC [options]``: print the table, exit 1 on any failure."""
    p = argparse.ArgumentParser(prog="forl-ma check", description="FoRL compliance check of a PettingZoo env")
    _add_check_arguments(p)
    args = p.parse_args(argv)
    try:
        return run_check(args)
    except (ValueError, TypeError) as exc:
        p.error(str(exc))
    return 2
