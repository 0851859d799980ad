"""``forl_ppo_config``: an RLlib PPO config (new API stack) for a FoRL method on any library env,
and the libsumo rule (one SUMO simulation per process) checked before RLlib builds anything.

What the config holds:

* the env: :class:`~forl_ma.integrations.rllib.env.FoRLGymEnv` (one agent) or
  ``FoRLMultiAgentEnv`` (several, one shared policy ``"shared"``), ``env_config={"env_spec": ...}``;
* :class:`~forl_ma.integrations.rllib.callbacks.FoRLMetrics` (r_env, r_pred, IF(h));
* method ``rc``: RC only (κ of the env's forecast spec, λ = 0); ``lc``: LC only (κ must be 0);
  ``rc+lc``: both; ``ppo``: the raw env, no forecasts. LC adds the
  :class:`~forl_ma.integrations.rllib.lc.ForecastTargets` learner connector and trains with
  :class:`~forl_ma.integrations.rllib.lc.FoRLPPOTorchLearner`;
* an env that declares action masks: RLlib's action-masking PPO module (masked logits, so
  sampling, the start-up check and training never propose a masked action) and RLlib's own
  env check off (it steps with unmasked random actions).

:class:`FoRLPPOConfig` is a ``PPOConfig`` whose ``validate()`` (run by ``build_algo``) also
applies :func:`check_one_simulation_per_process`.
"""

from __future__ import annotations

import functools
from typing import Any

from ray.rllib.algorithms.ppo import PPOConfig

from forl_ma.envs.spec import EnvSpec, build_env
from forl_ma.forl.spec import LossConditioningSpec
from forl_ma.integrations.rllib.callbacks import FoRLMetrics
from forl_ma.integrations.rllib.env import SHARED_POLICY, FoRLGymEnv, env_spec_of, make_rllib_env
from forl_ma.integrations.rllib.lc import FORL_LC_KEY, ForecastTargets, FoRLPPOTorchLearner
from forl_ma.runs.config import ConfigError

__all__ = ["METHODS", "SHARED_POLICY", "FoRLPPOConfig", "check_one_simulation_per_process", "forl_ppo_config"]

METHODS = ("ppo", "rc", "lc", "rc+lc")
#: the module id every agent of a multi-agent env maps to (parameter sharing)


def uses_libsumo(spec: EnvSpec) -> bool:
    """Whether ``spec``'s env runs SUMO through libsumo (one simulation per process); builds
    the env once without resetting it (no simulation starts)."""
    env = build_env(spec)
    try:
        return getattr(env.unwrapped, "backend", None) == "libsumo"
    finally:
        env.close()


def envs_per_process(config: Any) -> dict[str, int]:
    """How many env copies each process of ``config`` holds: ``{"env runner": n,
    "driver": n}`` (the driver's local env runner samples when there are no remote runners or
    ``create_env_on_local_worker``; evaluation without remote evaluation runners also runs there)."""
    per_runner = int(config.num_envs_per_env_runner)
    driver = 0
    if config.num_env_runners == 0 or getattr(config, "create_env_on_local_worker", False):
        driver += per_runner
    if config.evaluation_interval and not config.evaluation_num_env_runners:
        driver += per_runner
    out = {"driver": driver}
    if config.num_env_runners > 0:
        out["env runner"] = per_runner
    if config.evaluation_interval and config.evaluation_num_env_runners:
        out["evaluation env runner"] = per_runner
    return out


def check_one_simulation_per_process(config: Any, libsumo: bool | None = None) -> None:
    """Raise :class:`~forl_ma.runs.config.ConfigError` when a libsumo env would hold two
    simulations in one process (RLlib would fail later with an IndexError in ``build_algo``).

    Args:
        config: an RLlib ``AlgorithmConfig`` whose env_config holds ``"env_spec"``.
        libsumo: whether the env is libsumo-backed; None: find out (:func:`uses_libsumo`).
    """
    if libsumo is None:
        try:
            spec = env_spec_of(config.env_config)
        except TypeError:
            return  # not one of ours
        libsumo = uses_libsumo(spec)
    if not libsumo:
        return
    crowded = {where: n for where, n in envs_per_process(config).items() if n > 1}
    if crowded:
        where = ", ".join(f"{n} envs in each {w} process" for w, n in crowded.items())
        raise ConfigError(
            f"libsumo runs one SUMO simulation per process, this RLlib config puts {where}. Fix: "
            "env_runners(num_envs_per_env_runner=1) and sample on remote runners "
            "(env_runners(num_env_runners=N ≥ 1), evaluation on evaluation_num_env_runners ≥ 1 "
            "or not at all), or give the env backend='traci' (slower, SUMO as a child process)"
        )


class FoRLPPOConfig(PPOConfig):
    """``PPOConfig`` + the libsumo rule in ``validate()`` (:func:`check_one_simulation_per_process`)."""

    def validate(self) -> None:
        super().validate()
        check_one_simulation_per_process(self, getattr(self, "forl_libsumo", None))


def _lc_connector(obs_space, act_space, *, horizon: int):
    return ForecastTargets(obs_space, act_space, horizon=horizon)


def _to_shared(agent_id, episode=None, **kwargs) -> str:
    return SHARED_POLICY


def forl_ppo_config(
    env_spec: EnvSpec,
    method: str = "rc+lc",
    *,
    lam: float | None = None,
    hidden: tuple[int, ...] = (256, 256),
    num_env_runners: int = 0,
    num_envs_per_env_runner: int = 1,
    seed: int | None = None,
) -> FoRLPPOConfig:
    """An RLlib PPO config that trains ``method`` on ``env_spec``'s env (module docstring).

    Args:
        env_spec: the env; FoRL methods need ``env_spec.forecast`` (L, κ, β); ``ppo`` needs none.
        method: one of :data:`METHODS`.
        lam: λ of eq. 10 for ``lc`` / ``rc+lc`` (default :class:`LossConditioningSpec`'s 0.5).
        hidden: the policy and value MLP layer sizes (the library's default 256-256).
        num_env_runners, num_envs_per_env_runner: RLlib's env-runner layout.
        seed: RLlib's ``debugging(seed=...)``.
    Returns:
        a :class:`FoRLPPOConfig`; set the usual PPO options on it (``.training(...)``), then
        ``.build_algo()``.
    Raises:
        ConfigError: a method that contradicts the spec (``rc`` with λ > 0, ``lc`` with κ > 0,
            a FoRL method without a forecast spec, ``ppo`` with one), a libsumo env with more
            than one simulation per process (at ``build_algo``).
    """
    if method not in METHODS:
        raise ConfigError(f"method must be one of {METHODS}, got {method!r}")
    forecast = env_spec.forecast
    if method == "ppo":
        if forecast is not None or lam:
            raise ConfigError("method 'ppo' trains on the raw env: give no forecast spec and no lam")
        lam_value = 0.0
    else:
        if forecast is None:
            raise ConfigError(f"method {method!r} needs a forecast spec: EnvSpec(..., forecast=ForecastSpec(...))")
        if method == "rc":
            if lam:
                raise ConfigError(f"method 'rc' trains with λ = 0, got lam={lam}; use 'rc+lc' for both terms")
            lam_value = 0.0
        else:
            if method == "lc" and forecast.kappa != 0:
                raise ConfigError(f"method 'lc' trains with κ = 0, got kappa={forecast.kappa}; use 'rc+lc'")
            lam_value = LossConditioningSpec().lam if lam is None else LossConditioningSpec(lam=lam).lam
    from ray.rllib.core.rl_module.default_model_config import DefaultModelConfig
    from ray.rllib.core.rl_module.multi_rl_module import MultiRLModuleSpec
    from ray.rllib.core.rl_module.rl_module import RLModuleSpec

    probe = make_rllib_env(env_spec)  # its spaces and masks; a SUMO env starts no simulation before reset
    try:
        cls, masked = type(probe), probe.masked
        libsumo = getattr(probe.par.unwrapped, "backend", None) == "libsumo"
    finally:
        probe.close()
    model = DefaultModelConfig(fcnet_hiddens=list(hidden), fcnet_activation="tanh", head_fcnet_hiddens=[])
    config = (
        FoRLPPOConfig()
        .environment(env=cls, env_config={"env_spec": env_spec}, disable_env_checking=masked)
        .framework("torch")
        .env_runners(num_env_runners=num_env_runners, num_envs_per_env_runner=num_envs_per_env_runner)
        .callbacks(FoRLMetrics)
    )
    config.forl_libsumo = libsumo
    config.forl_method = method
    module_class = None
    if masked:
        from ray.rllib.examples.rl_modules.classes.action_masking_rlm import ActionMaskingTorchRLModule

        module_class = ActionMaskingTorchRLModule
    spec = RLModuleSpec(module_class=module_class, model_config=model) if module_class else None
    if cls is not FoRLGymEnv:
        config.multi_agent(policies={SHARED_POLICY}, policy_mapping_fn=_to_shared)
        config.rl_module(rl_module_spec=MultiRLModuleSpec(rl_module_specs={SHARED_POLICY: spec or RLModuleSpec()}))
    elif spec is not None:
        config.rl_module(rl_module_spec=spec)
    config.rl_module(model_config=model)
    if lam_value > 0:
        assert forecast is not None
        config.learners(
            learner_class=FoRLPPOTorchLearner,
            learner_connector=functools.partial(_lc_connector, horizon=forecast.horizon),
            learner_config_dict={FORL_LC_KEY: {"lam": lam_value, "beta": forecast.beta, "horizon": forecast.horizon}},
        )
    if seed is not None:
        config.debugging(seed=seed)
    return config
