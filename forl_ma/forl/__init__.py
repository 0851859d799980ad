"""FoRL on the env side: the augmented action layout (eq. 4–7), forecast scoring (eq. 8's
mismatch, IF(h) windows), the forecast ledger (eq. 8) and the PettingZoo wrapper that makes
chosen agents announce their next L actions."""

from forl_ma.forl.layout import ActionLayout, PrimitiveAction, decay_weights, rc_weights
from forl_ma.forl.ledger import ForecastLedger, rc_reward
from forl_ma.forl.outcomes import ForecastStats, IFWindow, mismatch, mismatch_batch
from forl_ma.forl.spec import ForecastSpec, LossConditioningSpec
from forl_ma.forl.wrapper import OBS_LAYOUTS, Announcement, FoRLWrapper

__all__ = [
    "ActionLayout",
    "Announcement",
    "FoRLWrapper",
    "ForecastLedger",
    "ForecastSpec",
    "ForecastStats",
    "IFWindow",
    "LossConditioningSpec",
    "OBS_LAYOUTS",
    "PrimitiveAction",
    "decay_weights",
    "mismatch",
    "mismatch_batch",
    "rc_reward",
    "rc_weights",
]
