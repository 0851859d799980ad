"""forl-ma: multi-agent coordination through forecasts (Forecasting-Conditioned RL)."""

__version__ = "0.1.0"
