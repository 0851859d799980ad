"""Coupled learners: agents that observe other agents' delivered forecasts.

Build such an env with ``forl_ma.envs.spec.build_env(EnvSpec(..., sharing=SharingSpec(...)))``.
"""

from forl_ma.coupling.forecast_sharing import ForecastSharingWrapper, upstream_neighbours

__all__ = ["ForecastSharingWrapper", "upstream_neighbours"]
