"""Learners: SB3 trainers with FoRL's loss conditioning (eq. 9–10) and the vec env that turns
PettingZoo envs into SB3 slots with parameter sharing."""
