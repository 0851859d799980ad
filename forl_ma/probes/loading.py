"""Turn what the user names on the command line into (env, policy per agent) for recording.

Accepted targets:

* a run folder with ``config.json`` and a checkpoint (``forl-ma train``): loaded with
  :func:`forl_ma.runs.training.load_run`; the env is rebuilt from the run's env spec with
  :func:`~forl_ma.envs.spec.build_env` (``env_kwargs`` override the run's options); one
  parameter-shared :class:`~forl_ma.probes.policies.SB3Policy` serves every agent;
* a model ``.zip`` saved by SB3 (``PPO``/``FoRLPPO``): needs ``env_name`` (a registered name
  or an import path) and ``trust_pickle`` (reading it unpickles it); a MultiDiscrete action
  space (or explicit ``forl`` options) means a FoRL model, whose env gets the forecast spec
  ``ForecastSpec(horizon=len(nvec), **forl)``;
* an RLlib checkpoint folder saved with :func:`forl_ma.integrations.rllib.save_checkpoint`
  (needs the ``rllib`` extra and ``trust_pickle``): its RLModule acts through
  :class:`~forl_ma.integrations.rllib.policy.RLModulePolicy` in the library's own env, rebuilt
  from the checkpoint's env spec;
* ``controller:NAME`` (NAME a key of ``forl_ma.envs.tsc.controllers.CONTROLLERS``, e.g.
  ``fixed_time``, ``max_pressure``): one scripted controller per signal of ``env_name``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from gymnasium import spaces
from stable_baselines3 import PPO

from forl_ma.envs.spec import EnvSpec, build_env
from forl_ma.envs.tsc import controllers as C
from forl_ma.forl.spec import ForecastSpec
from forl_ma.integrations.rllib.policy import probe_parts as rllib_probe_parts
from forl_ma.probes.policies import ControllerPolicy, ProbePolicy, SB3Policy
from forl_ma.runs.checkpoint import load_sb3_zip
from forl_ma.runs.teams import Team
from forl_ma.runs.training import load_run

__all__ = ["ProbeTarget", "load_target"]


@dataclass
class ProbeTarget:
    """What to record: ``env`` and the policy of each of its agents."""

    label: str
    env: object
    policies: dict[str, ProbePolicy]
    info: dict = field(default_factory=dict)


def load_target(
    target: str,
    env_name: str | None = None,
    env_kwargs: dict | None = None,
    forl: dict | None = None,
    deterministic: bool = True,
    label: str | None = None,
    trust_pickle: bool = False,
) -> ProbeTarget:
    """Build a :class:`ProbeTarget` from a run folder, model zip or ``controller:NAME``.

    Args:
        target: what to probe (module docstring).
        env_name: the env (registered name or import path) of a model zip or controllers.
        env_kwargs: env options (for a run folder: merged over the run's).
        forl: ForecastSpec fields for a model zip's FoRL wrapper.
    A run folder's model is read from safetensors (nothing in it is executed); a model
    ``.zip`` can only be read by unpickling it and is refused unless ``trust_pickle``.

    Raises:
        ValueError, FileNotFoundError: an unknown controller, a missing env, no such target.
        forl_ma.runs.checkpoint.UntrustedPickleError: a model zip without ``trust_pickle``.
    """
    env_kwargs = dict(env_kwargs or {})
    if target.startswith("controller:"):
        kind = target.split(":", 1)[1]
        if kind not in C.CONTROLLERS:
            raise ValueError(f"unknown controller {kind!r}; known: {sorted(C.CONTROLLERS)}")
        if env_name is None:
            raise ValueError("a controller target needs --env (e.g. intersection_v0)")
        spec = EnvSpec(env_name, kwargs=env_kwargs)
        if kind == "actuated":
            probe_env = build_env(spec)
            extra = C.ActuatedController.env_kwargs(*probe_env.possible_agents)
            probe_env.close()
            spec = spec.replace(kwargs=extra)
        env = build_env(spec)
        ctrls = C.make_controllers(env, kind)
        pols = {a: ControllerPolicy(c, name=kind) for a, c in ctrls.items()}
        return ProbeTarget(
            label or kind,
            env,
            pols,
            {"kind": "controller", "controller": kind, "env": spec.label, "env_kwargs": dict(spec.kwargs)},
        )
    path = Path(target)
    if _is_rllib_checkpoint(path):
        env, policies, info = rllib_probe_parts(path, env_name, env_kwargs, deterministic, trust_pickle)
        return ProbeTarget(label or path.name, env, policies, info)
    if path.is_dir():
        config, model = load_run(path, trust_pickle=trust_pickle)
        if env_name is not None and env_name != config.env.label:
            raise ValueError(f"run {path} was trained on {config.env.label!r}, not {env_name!r}")
        env = build_env(config.env.replace(kwargs=env_kwargs))
        if isinstance(model, Team):  # a team run: each group's model and the partners, every agent probed
            shared: dict[int, Any] = {}  # one SB3Policy per group model, shared by its agents
            policies = {
                a: shared.setdefault(id(p), SB3Policy(p, deterministic=deterministic, name=f"{path.name}:{a}"))
                if hasattr(p, "predict")
                else p
                for a, p in model.policies(env).items()
            }
        else:
            pol = SB3Policy(model, deterministic=deterministic, name=path.name)
            policies = {a: pol for a in env.possible_agents}
        info = {"kind": "run", "path": str(path), "config": config.to_dict(), "env_kwargs": env_kwargs}
        run_json = path / "run.json"
        if run_json.exists():
            try:
                info["run"] = json.loads(run_json.read_text())
            except json.JSONDecodeError:
                pass
        return ProbeTarget(label or path.name, env, policies, info)
    if path.suffix == ".zip" and path.exists():
        if env_name is None:
            raise ValueError(f"model file {path} needs --env (a run folder carries its env in config.json)")
        model = load_sb3_zip(path, PPO, trust_pickle=trust_pickle, device="cpu")
        space = model.action_space
        forecast = None
        if isinstance(space, spaces.MultiDiscrete) or forl:
            opts = dict(forl or {})
            if isinstance(space, spaces.MultiDiscrete):
                opts.setdefault("horizon", int(len(space.nvec)))
            if "horizon" not in opts:
                raise ValueError("a continuous FoRL model zip needs the FoRL horizon (--forl-horizon)")
            forecast = ForecastSpec(**{"kappa": 0.0, **opts})
        env = build_env(EnvSpec(env_name, kwargs=env_kwargs, forecast=forecast))
        pol = SB3Policy(model, deterministic=deterministic, name=path.stem)
        return ProbeTarget(
            label or path.stem,
            env,
            {a: pol for a in env.possible_agents},
            {"kind": "model", "path": str(path), "env": env_name, "forl": forl},
        )
    raise FileNotFoundError(
        f"{target!r} is neither a run folder (config.json + checkpoints/), a model .zip, an RLlib checkpoint "
        "nor controller:NAME"
    )


def _is_rllib_checkpoint(path: Path) -> bool:
    """An RLlib algorithm checkpoint folder (checked without importing ray)."""
    return path.is_dir() and (path / "learner_group" / "learner" / "rl_module").is_dir()
