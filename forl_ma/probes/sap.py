"""Supervised Action Prediction: SAP and SAP_IS (paper appendix C, Chung et al. 2024).

Input at step t: the last K = 10 tokens j = t-9 .. t, token j = (S_j, A_{j-1}) — the state and
the *previous* action, so the predictor sees exactly what the agent has when it announces at t
(S_t but not A_t). States are standardised with training-split statistics; the previous action
is one-hot over n + 1 slots (slot n = "no previous action", used at the episode start) for
discrete actions, or (A_{j-1}, 0) / (0, 1) for continuous ones. Token features are linearly
projected to the 128-d embedding (a linear map of [state, action] is the paper's "states
linearly projected ... concatenated with embedded past actions"). Tokens before the episode
start are padding, masked out of attention.

Output: one multi-head model per (agent, variant) predicting A_t, ..., A_{t+h_max-1} at once
(h_max = max of the requested horizons); Acc_seq(h) / Err_seq(h) use its first h outputs, each
the per-step argmax (discrete) or mean (continuous). Training: cross-entropy (discrete) or MSE
(continuous) summed over the steps whose target lies inside the episode (the rest are masked),
so every step of an episode is a training sample. Evaluation: only samples where t+h-1 lies
inside the episode count for horizon h.

SAP_IS: the policy's last hidden layer activations (recorded ``hidden``) at *every* history step
j are standardised, passed through a feature encoder (Linear-ReLU-Linear to 128) and added to
the token embedding.

The raw state of a FoRL agent is the env's observation without the forecast feedback (see
``recording``), so SAP sees the same inputs for FoRL and non-FoRL agents; the hidden activations
of a FoRL policy do depend on the feedback it received.
"""

from __future__ import annotations

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from forl_ma.forl.layout import PrimitiveAction
from forl_ma.probes.dataset import AgentTrajectories, history_index
from forl_ma.probes.metrics import acc_seq, err_seq, future_windows, valid_starts
from forl_ma.probes.transformer import HistoryEncoder, Normalizer, TransformerConfig, fit

__all__ = ["SAP", "prev_action_features"]


def prev_action_features(tr: AgentTrajectories, spec: PrimitiveAction) -> np.ndarray:
    """(N, n+1) one-hot of A_{j-1} (slot n at episode start), or (N, d+1) for continuous."""
    n = len(tr)
    first = np.ones(n, dtype=bool)
    first[1:] = tr.episode[1:] != tr.episode[:-1]
    if spec.discrete:
        prev = np.empty(n, dtype=np.int64)
        prev[1:] = tr.actions[:-1]
        prev[first] = spec.n
        out = np.zeros((n, spec.n + 1), dtype=np.float32)
        out[np.arange(n), prev] = 1.0
        return out
    a = np.asarray(tr.actions, dtype=np.float32).reshape(n, -1)
    out = np.zeros((n, a.shape[1] + 1), dtype=np.float32)
    out[1:, :-1] = a[:-1]
    out[first, :-1] = 0.0
    out[first, -1] = 1.0
    return out


def _future_targets(tr: AgentTrajectories, h: int, spec: PrimitiveAction):
    """Targets A_{i+k}, k < h, and their validity (same episode)."""
    n = len(tr)
    idx = np.arange(n)[:, None] + np.arange(h)[None, :]
    ok = idx < n
    idx_c = np.where(ok, idx, n - 1)
    ok &= tr.episode[idx_c] == tr.episode[:, None]
    if spec.discrete:
        tgt = np.where(ok, tr.actions[idx_c], -100).astype(np.int64)
    else:
        tgt = np.asarray(tr.actions, dtype=np.float32).reshape(n, -1)[idx_c]
    return tgt, ok


class _SplitTensors:
    def __init__(self, tr: AgentTrajectories, spec: PrimitiveAction, sap: SAP):
        tr.require_nonempty("split")
        if tr.obs.shape[1] != sap.obs_dim:
            raise ValueError(f"observation dimension {tr.obs.shape[1]} does not match the trained SAP ({sap.obs_dim})")
        self.feats = torch.from_numpy(np.concatenate([sap.s_norm(tr.obs), prev_action_features(tr, spec)], axis=1))
        self.hidden = None
        if sap.use_hidden:
            if tr.hidden is None:
                raise ValueError("SAP_IS needs recorded hidden activations, but this dataset has none")
            self.hidden = torch.from_numpy(sap.h_norm(tr.hidden))
        self.hist = torch.from_numpy(history_index(tr.episode, np.arange(len(tr)), sap.cfg.history))
        tgt, ok = _future_targets(tr, sap.h_max, spec)
        self.tgt = torch.from_numpy(tgt)
        self.ok = torch.from_numpy(ok)

    def batch(self, idx):
        idx = torch.as_tensor(idx, dtype=torch.long)
        h = self.hist[idx]
        pad = h < 0
        hc = h.clamp(min=0)
        x = self.feats[hc]
        extra = self.hidden[hc] if self.hidden is not None else None
        return x, pad, extra


class _SAPNet(nn.Module):
    def __init__(self, in_dim, out_dim, cfg, extra_dim):
        super().__init__()
        self.enc = HistoryEncoder(in_dim, cfg, extra_dim)
        self.head = nn.Linear(cfg.emb_dim, out_dim)

    def forward(self, x, pad, extra=None):
        return self.head(self.enc(x, pad, extra))


class SAP:
    """Supervised action predictor for one agent.

    Args:
        spec: the agent's primitive action space.
        horizons: the horizons h to report; the model predicts max(horizons) steps.
        use_hidden: ``True`` for SAP_IS (needs recorded ``hidden``).
        cfg: Transformer/training settings (paper defaults).
    """

    def __init__(
        self, spec: PrimitiveAction, horizons=(2, 5, 10), use_hidden: bool = False, cfg: TransformerConfig | None = None
    ):
        if not horizons or min(horizons) < 1:
            raise ValueError(f"horizons must be positive integers, got {horizons}")
        self.spec = spec
        self.horizons = sorted(int(h) for h in horizons)
        self.h_max = self.horizons[-1]
        self.use_hidden = use_hidden
        self.cfg = cfg or TransformerConfig()
        self.net: _SAPNet | None = None
        self.history: dict = {}

    @property
    def name(self) -> str:
        return "SAP_IS" if self.use_hidden else "SAP"

    def fit(self, train: AgentTrajectories, val: AgentTrajectories, progress: bool = False) -> dict:
        """Train on ``train`` with early stopping on ``val``; returns the training history."""
        train.require_nonempty("training split")
        val.require_nonempty("validation split")
        valid_starts(train.episode, self.h_max)  # raises if h_max exceeds every episode
        if train.obs.shape[1:] != val.obs.shape[1:]:
            raise ValueError(f"train/val observation shapes differ: {train.obs.shape[1:]} vs {val.obs.shape[1:]}")
        torch.manual_seed(self.cfg.seed)
        self.obs_dim = train.obs.shape[1]
        self.s_norm = Normalizer(train.obs)
        if self.use_hidden:
            if train.hidden is None:
                raise ValueError("SAP_IS needs recorded hidden activations, but the training split has none")
            self.h_norm = Normalizer(train.hidden)
        tt = _SplitTensors(train, self.spec, self)
        vt = _SplitTensors(val, self.spec, self)
        out_dim = self.h_max * (self.spec.n if self.spec.discrete else self.spec.dim)
        extra_dim = train.hidden.shape[1] if self.use_hidden else 0
        self.net = _SAPNet(tt.feats.shape[1], out_dim, self.cfg, extra_dim)
        data = {"train": tt, "val": vt}

        def loss_fn(model, idx, split):
            d = data[split]
            x, pad, extra = d.batch(idx)
            out = model(x, pad, extra)
            it = torch.as_tensor(idx, dtype=torch.long)
            if self.spec.discrete:
                return F.cross_entropy(out.reshape(-1, self.spec.n), d.tgt[it].reshape(-1), ignore_index=-100)
            pred = out.reshape(len(idx), self.h_max, self.spec.dim)
            m = d.ok[it].unsqueeze(-1).float()
            return (((pred - d.tgt[it]) ** 2) * m).sum() / (m.sum() * self.spec.dim).clamp(min=1.0)

        self.history = fit(self.net, loss_fn, len(train), len(val), self.cfg, progress=progress, desc=self.name)
        return self.history

    def predict(self, data: AgentTrajectories, starts: np.ndarray | None = None) -> np.ndarray:
        """Predicted (A_t, ..., A_{t+h_max-1}) for each step index in ``starts`` (default all):
        (M, h_max) ints or (M, h_max, d) floats."""
        if self.net is None:
            raise RuntimeError("SAP.predict called before fit")
        d = _SplitTensors(data, self.spec, self)
        starts = np.arange(len(data)) if starts is None else np.asarray(starts, dtype=np.int64)
        outs = []
        self.net.eval()
        with torch.no_grad():
            for s in range(0, len(starts), self.cfg.eval_batch_size):
                idx = starts[s : s + self.cfg.eval_batch_size]
                x, pad, extra = d.batch(idx)
                o = self.net(x, pad, extra)
                if self.spec.discrete:
                    outs.append(o.reshape(len(idx), self.h_max, self.spec.n).argmax(-1).numpy())
                else:
                    outs.append(o.reshape(len(idx), self.h_max, self.spec.dim).numpy())
        if not outs:
            shape = (0, self.h_max) if self.spec.discrete else (0, self.h_max, self.spec.dim)
            return np.zeros(shape)
        return np.concatenate(outs)

    def evaluate(self, data: AgentTrajectories, horizons=None, subset: np.ndarray | None = None) -> dict[int, float]:
        """Acc_seq(h) (discrete, fraction) or Err_seq(h) (continuous) for each horizon.

        Args:
            subset: optional step indices (duplicates allowed, e.g. nearest-neighbour
                matches); for each h only those with t+h-1 inside the episode are scored.
        """
        data.require_nonempty("evaluation split")
        horizons = self.horizons if horizons is None else [int(h) for h in horizons]
        if max(horizons) > self.h_max:
            raise ValueError(f"horizon {max(horizons)} exceeds the trained horizon {self.h_max}")
        pred = self.predict(data)
        res = {}
        for h in horizons:
            starts = valid_starts(data.episode, h)
            if subset is not None:
                ok = np.zeros(len(data), dtype=bool)
                ok[starts] = True
                starts = np.asarray(subset, dtype=np.int64)[ok[np.asarray(subset, dtype=np.int64)]]
                if starts.size == 0:
                    res[h] = float("nan")
                    continue
            p = pred[starts, :h]
            a = future_windows(np.asarray(data.actions), starts, h)
            res[h] = acc_seq(p, a) if self.spec.discrete else err_seq(p, a)
        return res
