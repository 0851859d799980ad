"""Bridges to other RL tooling: :mod:`forl_ma.integrations.tune` (Ray Tune as the sweep engine).
Their third-party packages are optional (``pip install "forl-ma[ray]"``)."""
