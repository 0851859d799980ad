"""FoRL agents: the wrapper that adds forecasts, its bookkeeping, and the trainers."""

from forl_ma.agents.forecast_ledger import ForecastLedger, mismatch, rc_reward
from forl_ma.agents.coupled import CoupledEnvFactory, ForecastSharingWrapper
from forl_ma.agents.forl_wrapper import FoRLWrapper

__all__ = ["CoupledEnvFactory", "FoRLWrapper", "ForecastLedger", "ForecastSharingWrapper", "mismatch", "rc_reward"]
