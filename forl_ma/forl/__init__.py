"""FoRL on the env side: the augmented action layout (eq. 4–7), the forecast ledger (eq. 8,
IF(h)) and the PettingZoo wrapper that makes chosen agents announce their next L actions."""

from forl_ma.forl.ledger import ForecastLedger, mismatch, rc_reward
from forl_ma.forl.spec import ForecastSpec, LossConditioningSpec
from forl_ma.forl.wrapper import Announcement, FoRLWrapper

__all__ = ["Announcement", "FoRLWrapper", "ForecastSpec", "LossConditioningSpec", "ForecastLedger", "mismatch", "rc_reward"]
