"""Which env a name stands for: registered names, import paths and callables.

An env reference (what ``--env`` and :class:`forl_ma.envs.spec.EnvSpec` take) is one of

- a registered name (:data:`ENV_MODULES`, or one added with :func:`register_env`);
- ``package.module``: a PettingZoo-style module exposing ``parallel_env(**kwargs)`` (or only
  ``env(**kwargs)``, an AEC env, converted), e.g. ``pettingzoo.sisl.pursuit_v6``;
- ``package.module:factory``: any callable in a module returning a parallel or AEC env;
- in Python, a callable returning one (give it as ``EnvSpec(env=my_factory)``; it must be
  picklable — a module-level function — to run in worker processes).

AEC envs are converted with PettingZoo's ``aec_to_parallel`` when their metadata says
``is_parallelizable``; otherwise :func:`make_parallel_env` raises an error naming the env.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any

from pettingzoo import AECEnv, ParallelEnv
from pettingzoo.utils.conversions import aec_to_parallel

__all__ = ["ENV_MODULES", "register_env", "registered_envs", "make_parallel_env", "env_label", "env_factory"]

#: The library's own envs, mapped to their modules.
ENV_MODULES: dict[str, str] = {
    "lunarlander_v0": "forl_ma.envs.lunarlander_v0",
    "highway_v0": "forl_ma.envs.highway_v0",
    "intersection_v0": "forl_ma.envs.intersection_v0",
    "arterial_v0": "forl_ma.envs.arterial_v0",
    "grid_v0": "forl_ma.envs.grid_v0",
    "tsc_v0": "forl_ma.envs.tsc_v0",
}

#: Names users registered with :func:`register_env` (this process only).
_USER_ENVS: dict[str, Callable[..., Any] | str] = {}

EnvRef = str | Callable[..., Any]


def register_env(name: str, factory: Callable[..., Any] | str) -> None:
    """Give a user env a short name usable wherever an env is taken (``EnvSpec(env=name)``).

    Args:
        name: the short name; must not shadow a built-in env or contain ``.`` / ``:``.
        factory: a callable ``factory(**kwargs) -> ParallelEnv | AECEnv``, or an import path
            (``package.module`` or ``package.module:factory``).
    Raises:
        ValueError: a bad or taken name. TypeError: a factory that is neither.

    A registration lives in the registering process; worker processes re-import modules, so
    register at module level (or pass the callable / import path itself) for subprocess envs.
    """
    if not isinstance(name, str) or not name or "." in name or ":" in name:
        raise ValueError(f"env name must be a non-empty string without '.' or ':', got {name!r}")
    if name in ENV_MODULES:
        raise ValueError(f"env name {name!r} is a built-in env; choose another name")
    if not (callable(factory) or isinstance(factory, str)):
        raise TypeError(f"factory for {name!r} must be a callable or an import path, got {type(factory).__name__}")
    _USER_ENVS[name] = factory


def registered_envs() -> list[str]:
    """Every registered name: built-in envs and this process's :func:`register_env` names."""
    return sorted({*ENV_MODULES, *_USER_ENVS})


def env_label(env: EnvRef) -> str:
    """A printable name of an env reference (a callable's ``module:qualname``)."""
    if isinstance(env, str):
        return env
    return f"{getattr(env, '__module__', '?')}:{getattr(env, '__qualname__', type(env).__name__)}"


def env_factory(env: EnvRef) -> Callable[..., Any]:
    """The callable ``factory(**kwargs)`` an env reference stands for.

    Raises:
        ValueError: an unknown name, a module that cannot be imported or has no env factory.
        TypeError: a reference that is neither a string nor a callable.
    """
    if callable(env) and not isinstance(env, str):
        return env
    if not isinstance(env, str) or not env:
        raise TypeError(f"env must be a registered name, an import path or a callable, got {env!r}")
    if env in _USER_ENVS:
        registered = _USER_ENVS[env]
        return env_factory(registered) if isinstance(registered, str) else registered
    if env in ENV_MODULES:
        return importlib.import_module(ENV_MODULES[env]).parallel_env
    if "." not in env and ":" not in env:
        raise ValueError(
            f"unknown env {env!r}; known envs: {', '.join(registered_envs())} "
            "(or give an import path such as pettingzoo.sisl.pursuit_v6)"
        )
    module_name, _, attr = env.partition(":")
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise ValueError(f"env {env!r}: cannot import module {module_name!r} ({exc})") from None
    if attr:
        factory = getattr(module, attr, None)
        if not callable(factory):
            raise ValueError(f"env {env!r}: module {module_name!r} has no callable {attr!r}")
        return factory
    for attr in ("parallel_env", "env"):
        factory = getattr(module, attr, None)
        if callable(factory):
            return factory
    raise ValueError(f"env {env!r}: module {module_name!r} exposes neither parallel_env() nor env()")


def make_parallel_env(env: EnvRef, **kwargs: Any) -> ParallelEnv:
    """Build the PettingZoo ``ParallelEnv`` that ``env`` refers to, with options ``kwargs``.

    Raises:
        ValueError: an unknown env, or an AEC env PettingZoo cannot run in parallel.
        TypeError: the factory returned something that is not a PettingZoo env, or it
            rejected ``kwargs`` (the message names the env).
    """
    factory = env_factory(env)
    label = env_label(env)
    try:
        made = factory(**kwargs)
    except TypeError as exc:
        raise TypeError(f"env {label!r}: {exc}") from exc
    if isinstance(made, ParallelEnv):
        return made
    if isinstance(made, AECEnv):
        if not made.metadata.get("is_parallelizable", False):
            made.close()
            raise ValueError(
                f"env {label!r} is an AEC env whose metadata does not declare is_parallelizable; "
                "PettingZoo cannot turn it into a parallel env (write a ParallelEnv for it)"
            )
        return aec_to_parallel(made)
    raise TypeError(f"env {label!r} built a {type(made).__name__}, not a PettingZoo ParallelEnv or AECEnv")
