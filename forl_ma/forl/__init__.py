"""FoRL on the env side: the augmented action layout (eq. 4–7), the forecast ledger (eq. 8,
IF(h)) and the PettingZoo wrapper that makes chosen agents announce their next L actions."""

from forl_ma.forl.ledger import ForecastLedger, mismatch, rc_reward
from forl_ma.forl.wrapper import FoRLWrapper

__all__ = ["FoRLWrapper", "ForecastLedger", "mismatch", "rc_reward"]
