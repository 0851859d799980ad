"""Run every probe on a recorded dataset and lay the results out as a table / JSON / CSV.

Per agent (a row): IF(h) from its announcements (FoRL agents, h ≤ L), SAP(h), SAP_IS(h) (when
hidden activations were recorded), WMU(h) (when the policy is a function of the observation),
Q (Lipschitz proxy), C (bzip2 bits per action of the test split's action sequence, episodes
concatenated in order) and, for FoRL discrete agents, the variable-length forecast of Fig. 4b.
Discrete values are fractions in [0, 1] (the table prints percent); continuous ones are
Err_seq in action units. A probe that cannot run for an agent is ``None`` with its reason in
``row["skipped"]``.
"""

from __future__ import annotations

import csv
import functools
import io
import math
import os
import time
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from forl_ma.probes.dataset import ProbeDataset
from forl_ma.probes.lipschitz import lipschitz_proxy
from forl_ma.probes.metrics import bits_per_action, internal_forecast, valid_starts, variable_length_forecast
from forl_ma.probes.policies import ProbePolicy
from forl_ma.probes.sap import SAP
from forl_ma.probes.transformer import TransformerConfig
from forl_ma.probes.wmu import WMU, wmu_supported
from forl_ma.utils.io import write_json_atomic, write_text_atomic

__all__ = ["ProbeConfig", "probe_agent", "probe_dataset", "format_table", "write_report", "report_rows_flat"]


@dataclass
class ProbeConfig:
    """Which probes to run and how.

    Attributes:
        horizons: forecast horizons h.
        model: Transformer/training settings shared by SAP, SAP_IS and WMU.
        thresholds: τ values of the variable-length forecast (Fig. 4b).
    """

    horizons: tuple[int, ...] = (2, 5, 10)
    model: TransformerConfig = field(default_factory=TransformerConfig)
    sap: bool = True
    sap_is: bool = True
    wmu: bool = True
    q: bool = True
    q_samples: int = 2000
    q_sigma: float = 0.05
    q_state_metric: str = "standardized"
    thresholds: tuple[float, ...] = (0.0, 0.5, 0.7, 0.9, 0.95, 0.99)
    progress: bool = False


def _check_horizons(ds: ProbeDataset, agent: str, horizons) -> None:
    for split in ("train", "val", "test"):
        tr = ds.get(split, agent)
        tr.require_nonempty(f"{split} split of agent {agent!r}")
    valid_starts(ds.get("test", agent).episode, max(horizons))


def probe_agent(
    ds: ProbeDataset, agent: str, policy: ProbePolicy | None, config: ProbeConfig, label: str | None = None
) -> dict:
    """All probes for one agent of ``ds``; ``policy`` (may be ``None``) is needed for WMU and Q."""
    horizons = sorted(int(h) for h in config.horizons)
    _check_horizons(ds, agent, horizons)
    spec = ds.action_specs[agent]
    train, val, test = (ds.get(s, agent) for s in ("train", "val", "test"))
    forl = (ds.meta or {}).get("forl") or None
    is_forl = forl is not None and agent in forl.get("agents", []) and test.forecasts is not None
    row: dict = {
        "label": label or agent,
        "agent": agent,
        "action": spec.to_json(),
        "metric": "acc_seq" if spec.discrete else "err_seq",
        "sizes": {s: len(ds.get(s, agent)) for s in ("train", "val", "test")},
        "horizons": horizons,
        "forl": forl if is_forl else None,
        "IF": {},
        "SAP": {},
        "SAP_IS": {},
        "WMU": {},
        "Q": None,
        "Q_detail": None,
        "C": None,
        "variable_length": None,
        "skipped": {},
        "training": {},
        "seconds": {},
    }
    # IF ------------------------------------------------------------------------------------
    if is_forl:
        L = test.forecasts.shape[1]
        for h in horizons:
            row["IF"][h] = internal_forecast(test.forecasts, test.actions, test.episode, h) if h <= L else None
        if any(h > L for h in horizons):
            row["skipped"]["IF"] = f"IF(h) is defined for h <= L = {L}"
        if spec.discrete and test.forecast_probs is not None:
            row["variable_length"] = variable_length_forecast(
                test.forecasts, test.forecast_probs, test.actions, test.episode, config.thresholds
            )
    else:
        row["IF"] = {h: None for h in horizons}
        row["skipped"]["IF"] = "not a FoRL agent (no announcements)"
    # SAP / SAP_IS --------------------------------------------------------------------------
    for name, enabled, use_hidden in (("SAP", config.sap, False), ("SAP_IS", config.sap_is, True)):
        if not enabled:
            row[name] = {h: None for h in horizons}
            row["skipped"][name] = "disabled"
            continue
        if use_hidden and train.hidden is None:
            row[name] = {h: None for h in horizons}
            row["skipped"][name] = "no hidden activations recorded (policy has no hidden layer)"
            continue
        t0 = time.perf_counter()
        sap = SAP(spec, horizons, use_hidden=use_hidden, cfg=config.model)
        row["training"][name] = _short_hist(sap.fit(train, val, progress=config.progress))
        row[name] = sap.evaluate(test, horizons)
        row["seconds"][name] = time.perf_counter() - t0
    # WMU -----------------------------------------------------------------------------------
    ok, why = wmu_supported(policy)
    if not config.wmu:
        ok, why = False, "disabled"
    if ok:
        t0 = time.perf_counter()
        wmu = WMU(spec, horizons, cfg=config.model, forl=forl if is_forl else None)
        row["training"]["WMU"] = _short_hist(wmu.fit(train, val, progress=config.progress))
        row["WMU"] = wmu.evaluate(test, policy, horizons)
        row["seconds"]["WMU"] = time.perf_counter() - t0
    else:
        row["WMU"] = {h: None for h in horizons}
        row["skipped"]["WMU"] = why
    # Q ---------------------------------------------------------------------------------------
    q_ok, q_why = wmu_supported(policy)
    if not config.q:
        q_ok, q_why = False, "disabled"
    if q_ok:
        try:
            qd = lipschitz_proxy(
                policy,
                test,
                n_samples=config.q_samples,
                sigma=config.q_sigma,
                state_metric=config.q_state_metric,
                action_dim=None if spec.discrete else spec.dim,
            )
            row["Q"], row["Q_detail"] = qd["Q"], qd
        except ValueError as e:
            row["skipped"]["Q"] = str(e)
    else:
        row["skipped"]["Q"] = q_why
    # C ---------------------------------------------------------------------------------------
    row["C"] = bits_per_action(
        test.actions,
        n=spec.n if spec.discrete else None,
        low=None if spec.discrete or not spec.low else np.asarray(spec.low),
        high=None if spec.discrete or not spec.high else np.asarray(spec.high),
    )
    return row


def _short_hist(h: dict) -> dict:
    return {k: h.get(k) for k in ("epochs", "best_epoch", "best_val_loss", "stop", "seconds")}


def probe_dataset(
    ds: ProbeDataset,
    policies: Mapping[str, ProbePolicy | None] | None,
    config: ProbeConfig | None = None,
    agents=None,
    label: str | None = None,
) -> dict:
    """Probe every agent (or ``agents``) of ``ds``; returns {"rows": [...], "meta": {...}}."""
    config = config or ProbeConfig()
    policies = policies or {}
    rows = []
    for a in agents or ds.agents:
        lab = f"{label}/{a}" if label and len(ds.agents) > 1 else (label or a)
        rows.append(probe_agent(ds, a, policies.get(a), config, label=lab))
    cfg = asdict(config)
    return {"rows": rows, "meta": {"dataset": ds.meta, "config": cfg, "created_unix": time.time()}}


def _fmt(v, discrete: bool) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "/"
    return f"{100 * v:.1f}" if discrete else f"{v:.3f}"


def format_table(report: dict | list[dict]) -> str:
    """Paper-style table: one block per row/agent, one line per horizon with IF, SAP, SAP_IS,
    WMU (percent for discrete, Err_seq for continuous), and Q, C on each line."""
    rows = report["rows"] if isinstance(report, dict) else report
    out = io.StringIO()
    head = f"{'agent':<28} {'h':>3} {'IF':>7} {'SAP':>7} {'SAP_IS':>7} {'WMU':>7} {'Q':>7} {'C':>6}"
    out.write(head + "\n" + "-" * len(head) + "\n")
    for r in rows:
        disc = r["metric"] == "acc_seq"
        for i, h in enumerate(r["horizons"]):
            g = functools.partial(_at_horizon, r, h)
            q = f"{r['Q']:.3f}" if (i == 0 and r["Q"] is not None) else ("/" if i == 0 else "")
            c = f"{r['C']:.3f}" if (i == 0 and r["C"] is not None) else ""
            name = r["label"] if i == 0 else ""
            out.write(
                f"{name:<28} {h:>3} {_fmt(g('IF'), disc):>7} {_fmt(g('SAP'), disc):>7} "
                f"{_fmt(g('SAP_IS'), disc):>7} {_fmt(g('WMU'), disc):>7} {q:>7} {c:>6}\n"
            )
        for k, why in r["skipped"].items():
            out.write(f"{'':<28}     ({k} skipped: {why})\n")
    out.write(
        "IF/SAP/SAP_IS/WMU: % of test steps whose full h-step sequence is forecast exactly "
        "(continuous: Err_seq); Q: Lipschitz proxy; C: bzip2 bits per action\n"
    )
    return out.getvalue()


def report_rows_flat(report: dict) -> list[dict]:
    """One flat record per (agent, h) for CSV."""
    flat = []
    for r in report["rows"]:
        for h in r["horizons"]:
            g = functools.partial(_at_horizon, r, h)
            flat.append(
                {
                    "label": r["label"],
                    "agent": r["agent"],
                    "metric": r["metric"],
                    "h": h,
                    "IF": g("IF"),
                    "SAP": g("SAP"),
                    "SAP_IS": g("SAP_IS"),
                    "WMU": g("WMU"),
                    "Q": r["Q"],
                    "C": r["C"],
                    "n_train": r["sizes"]["train"],
                    "n_val": r["sizes"]["val"],
                    "n_test": r["sizes"]["test"],
                }
            )
    return flat


def _at_horizon(row: dict, h: int, key: str):
    """``row[key]`` at horizon ``h`` (JSON round trips turn the int keys into strings)."""
    return row[key].get(h, row[key].get(str(h)))


def write_report(report: dict, path: str | os.PathLike) -> tuple[Path, Path]:
    """Write ``path`` (.json) and the same stem .csv atomically; returns both paths."""
    path = Path(path)
    if path.suffix != ".json":
        path = path / "probe_report.json"
    write_json_atomic(path, report, nan_as_null=True)
    flat = report_rows_flat(report)
    buf = io.StringIO()
    if flat:
        w = csv.DictWriter(buf, fieldnames=list(flat[0]))
        w.writeheader()
        w.writerows(flat)
    csv_path = path.with_suffix(".csv")
    write_text_atomic(csv_path, buf.getvalue())
    return path, csv_path
