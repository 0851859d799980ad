"""Run management: configs, training into run folders, evaluation, metrics logging."""
