"""Coupled learners: agents that observe other agents' delivered forecasts."""

from forl_ma.coupling.forecast_sharing import CoupledEnvFactory, ForecastSharingWrapper

__all__ = ["CoupledEnvFactory", "ForecastSharingWrapper"]
