"""The paper's comparison methods, each trainable as a ``RunConfig.method`` / ``--method`` value.

- ``terl`` (:mod:`.terl`, appendix D): PPO on r_env + α·log q(a_t | z_t, z_{t+1}, a_{t−1}) from
  an online predictor, as an SB3 ``VecEnvWrapper``; settings in :class:`.spec.TERLSpec`.
- ``exforl`` (:mod:`.exforl`, section 4.3): FoRL's wrapper, feedback and IF(h) bookkeeping, but
  the forecasts come from a separate network trained on the policy's own future actions.
- ``chunking`` (:mod:`.chunking`, section 4.3): open-loop action chunks of L actions, executed
  without reading the observations in between (``EnvSpec.chunk``).
- ``fao`` (Table 3): FoRL without forecast feedback (``ForecastSpec.feedback = False``); no
  module of its own.

Nothing is imported here, so ``forl_ma.baselines.spec`` stays free of torch.
"""
