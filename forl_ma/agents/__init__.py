"""Learners: SB3 trainers with FoRL's loss conditioning (eq. 9–10) and the vec envs that turn
PettingZoo envs into SB3 slots: ``vec_env.ParallelVecEnv`` (parameter sharing), ``groups``
(one policy per group of identical spaces), ``partners`` (agents acting from a given policy),
``workers`` (worker processes kept in step; ``WorkerError``)."""
