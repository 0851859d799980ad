"""Small run configs for the tests, built the way users build them (RunConfig.for_method)."""

from forl_ma.envs.spec import EnvSpec
from forl_ma.runs.config import AlgoSpec, RunConfig

_FORECAST = ("horizon", "kappa", "beta", "feedback")
_LOSS = ("lam", "entropy_heads")
_ALGO = ("algo", "n_envs", "subprocess", "seed", "net_arch", "torch_threads")


def run_config(
    method="rc+lc", env="lunarlander_v0", env_kwargs=None, glosa=None, timesteps=1000, algo_kwargs=None, **fields
) -> RunConfig:
    """``RunConfig.for_method`` with the specs' fields given flat (``horizon=3, kappa=0.1, n_envs=2``)."""
    forecast = {k: fields.pop(k) for k in _FORECAST if k in fields}
    loss = {k: fields.pop(k) for k in _LOSS if k in fields}
    algo = {k: fields.pop(k) for k in _ALGO if k in fields}
    if fields:
        raise TypeError(f"unknown fields {sorted(fields)}")
    return RunConfig.for_method(
        method,
        EnvSpec(env, kwargs=env_kwargs or {}, glosa=glosa),
        forecast=forecast or None,
        loss=loss or None,
        timesteps=timesteps,
        algo=AlgoSpec(kwargs=algo_kwargs or {}, **algo),
    )
