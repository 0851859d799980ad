"""Post-hoc forecastability probes for any agent: recording, SAP / SAP_IS, WMU, IF, Q, C.

Light at import time: the metric functions need only NumPy; the Transformer probes import
torch when their modules are imported (``forl_ma.probes.sap`` etc.).

Quick use::

    from forl_ma.probes import record_dataset, probe_dataset, ProbeConfig, format_table
    ds = record_dataset(env, {"agent_0": model}, n_train=100_000, n_val=50_000, n_test=50_000)
    report = probe_dataset(ds, {"agent_0": SB3Policy(model)}, ProbeConfig(horizons=(2, 5, 10)))
    print(format_table(report))
"""

import importlib

from forl_ma.probes.metrics import (
    acc_seq,
    bits_per_action,
    err_seq,
    internal_forecast,
    valid_starts,
    variable_length_forecast,
)

__all__ = [
    "acc_seq",
    "err_seq",
    "bits_per_action",
    "internal_forecast",
    "valid_starts",
    "variable_length_forecast",
    # lazily imported (torch / gymnasium):
    "ActionSpec",
    "AgentTrajectories",
    "ProbeDataset",
    "save_dataset",
    "load_dataset",
    "ProbePolicy",
    "PolicyOutput",
    "SB3Policy",
    "CallablePolicy",
    "as_probe_policy",
    "record_dataset",
    "record_split",
    "SAP",
    "WMU",
    "TransformerConfig",
    "lipschitz_proxy",
    "state_visitation_test",
    "nearest_neighbours",
    "ProbeConfig",
    "probe_agent",
    "probe_dataset",
    "format_table",
    "write_report",
    "ControllerPolicy",
    "load_target",
    "ProbeTarget",
    "probe_target",
]

_LAZY = {
    "ActionSpec": "dataset",
    "AgentTrajectories": "dataset",
    "ProbeDataset": "dataset",
    "save_dataset": "dataset",
    "load_dataset": "dataset",
    "ProbePolicy": "policies",
    "PolicyOutput": "policies",
    "SB3Policy": "policies",
    "CallablePolicy": "policies",
    "as_probe_policy": "policies",
    "record_dataset": "recording",
    "record_split": "recording",
    "SAP": "sap",
    "WMU": "wmu",
    "TransformerConfig": "transformer",
    "lipschitz_proxy": "lipschitz",
    "state_visitation_test": "state_visitation",
    "nearest_neighbours": "state_visitation",
    "ProbeConfig": "report",
    "probe_agent": "report",
    "probe_dataset": "report",
    "format_table": "report",
    "write_report": "report",
    "ControllerPolicy": "policies",
    "load_target": "loading",
    "ProbeTarget": "loading",
    "probe_target": "pipeline",
}


def __getattr__(name):
    if name in _LAZY:
        return getattr(importlib.import_module(f"forl_ma.probes.{_LAZY[name]}"), name)
    raise AttributeError(f"module 'forl_ma.probes' has no attribute {name!r}")
