"""A picklable env factory with GLOSA (for worker processes and benchmarks).

Until the traffic env takes ``glosa=`` itself, :class:`GlosaEnvFactory` builds
``make_parallel_env(name, **env_kwargs)``, calls :func:`~forl_ma.glosa.attach.attach_glosa`
right after construction (in the calling process: one SUMO simulation per worker) and, when
``forl`` is given, wraps the env in ``FoRLWrapper(env, **forl, channel=env.forecast_channel,
step_length=env.delta_t)`` — the wrapper publishes each decision's announcement into the
GLOSA channel before ``env.step`` runs the seconds in which the fleet reads it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from pettingzoo import ParallelEnv

from forl_ma.glosa.attach import attach_glosa

__all__ = ["GlosaEnvFactory"]


@dataclass(frozen=True)
class GlosaEnvFactory:
    """Zero-argument, picklable builder of a traffic env with GLOSA.

    Args:
        name: registered env name (``"intersection_v0"``, ``"arterial_v0"``, ...).
        env_kwargs: the env's keyword options.
        glosa: :class:`~forl_ma.glosa.config.GlosaConfig` fields as a dict, or None (no GLOSA:
            the plain env, FoRL-wrapped without a channel).
        forl: ``FoRLWrapper`` options (``horizon``, ``kappa``, ``beta``, ``feedback``, ...), or
            None for the raw env (a PPO light: the ``"auto"`` publisher announces its action).
    """

    name: str
    env_kwargs: dict = field(default_factory=dict)
    glosa: dict | None = None
    forl: dict | None = None

    def __call__(self) -> ParallelEnv:
        from forl_ma.envs.registry import make_parallel_env

        env = make_parallel_env(self.name, **self.env_kwargs)
        if self.glosa is not None:
            try:
                attach_glosa(env, self.glosa)
            except Exception:
                env.close()
                raise
        if self.forl is None:
            return env
        from forl_ma.forl import FoRLWrapper

        forl = dict(self.forl)
        forl.setdefault("channel", getattr(env, "forecast_channel", None))
        forl.setdefault("step_length", float(env.delta_t))
        return FoRLWrapper(env, **forl)
