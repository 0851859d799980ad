"""Sweeps: a spec (TOML) expanded to trials with stable ids, run as separate processes locally
or as Ray Tune trials, resumable after any kill, gathered into one table with frontier plots.

    forl-ma sweep sweep.toml --out sweeps/ll_kappa            # local: as many trials as cores
    forl-ma sweep sweep.toml --out sweeps/ll_kappa --ray local  # the same trials on Ray Tune

Modules: :mod:`~forl_ma.sweeps.spec` (file format, expansion, ids), :mod:`~forl_ma.sweeps.trial`
(one trial: train or resume, then evaluate), :mod:`~forl_ma.sweeps.local` (the process
engine), :mod:`~forl_ma.sweeps.results` (tables and plots), :mod:`~forl_ma.sweeps.runner`
(:func:`run_sweep`, what the command runs), :mod:`~forl_ma.sweeps.cli`; the Ray Tune engine is
:mod:`forl_ma.integrations.tune`.
"""
