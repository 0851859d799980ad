"""State-visitation test (paper section 4.2, Table 2).

An SAP (SAP_IS by default, as in Table 2) is trained on agent A's data (e.g. PPO) and evaluated
(i) on A's full test set and (ii) on the matched subset D̃_A: for every test state of agent B
(e.g. FoRL) its nearest neighbour among A's test states (Euclidean distance on states
standardised with A's training statistics; with replacement, so a state of A matched by
several of B's states counts several times). If B preferred states where A's actions are easy
to forecast, accuracy on D̃_A would be higher than on the full set.
"""

from __future__ import annotations

import numpy as np
import torch

from forl_ma.forl.layout import PrimitiveAction
from forl_ma.probes.dataset import AgentTrajectories
from forl_ma.probes.sap import SAP
from forl_ma.probes.transformer import Normalizer, TransformerConfig

__all__ = ["nearest_neighbours", "state_visitation_test"]


def nearest_neighbours(reference: np.ndarray, query: np.ndarray, chunk: int = 2048) -> tuple[np.ndarray, np.ndarray]:
    """Index into ``reference`` of the nearest row for every row of ``query`` (Euclidean), and the
    distances. Both arrays (N, d) with the same d."""
    reference = np.asarray(reference, dtype=np.float32)
    query = np.asarray(query, dtype=np.float32)
    if reference.ndim != 2 or query.ndim != 2 or reference.shape[1] != query.shape[1]:
        raise ValueError(f"reference {reference.shape} and query {query.shape} must be (N, d) with the same d")
    if len(reference) == 0 or len(query) == 0:
        raise ValueError("nearest_neighbours: empty reference or query set")
    ref = torch.from_numpy(reference)
    idx, dist = [], []
    for s in range(0, len(query), chunk):
        d = torch.cdist(torch.from_numpy(query[s : s + chunk]), ref)
        m = d.min(dim=1)
        idx.append(m.indices.numpy())
        dist.append(m.values.numpy())
    return np.concatenate(idx), np.concatenate(dist)


def state_visitation_test(
    train_a: AgentTrajectories,
    val_a: AgentTrajectories,
    test_a: AgentTrajectories,
    test_b: AgentTrajectories,
    spec: PrimitiveAction,
    horizons=(2, 5, 10),
    use_hidden: bool = True,
    cfg: TransformerConfig | None = None,
    sap: SAP | None = None,
    progress: bool = False,
) -> dict:
    """Train (or reuse ``sap``) on agent A; evaluate on A's full test set and on the subset of
    A's test set nearest to B's test states.

    Returns:
        {"full": {h: acc}, "matched": {h: acc}, "n_matched", "n_unique_matched",
        "mean_nn_distance" (standardised units), "variant"}.
    """
    if test_a.obs.shape[1] != test_b.obs.shape[1]:
        raise ValueError(
            f"agents A and B have different observation sizes ({test_a.obs.shape[1]} vs {test_b.obs.shape[1]})"
        )
    if sap is None:
        sap = SAP(spec, horizons, use_hidden=use_hidden, cfg=cfg)
        sap.fit(train_a, val_a, progress=progress)
    norm = Normalizer(train_a.obs)
    idx, dist = nearest_neighbours(norm(test_a.obs), norm(test_b.obs))
    return {
        "variant": sap.name,
        "full": sap.evaluate(test_a, horizons),
        "matched": sap.evaluate(test_a, horizons, subset=idx),
        "n_matched": int(len(idx)),
        "n_unique_matched": int(len(np.unique(idx))),
        "mean_nn_distance": float(dist.mean()),
    }
