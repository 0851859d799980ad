"""The Transformer history encoder shared by SAP, SAP_IS and the WMU dynamics model, and a small
training loop with early stopping (appendices B and C).

Hyperparameters (paper): embedding 128, 8 heads, 3 encoder layers, dropout 0.1, Adam 1e-3,
batch 128, a 10-step history. Not fixed by the paper and chosen here: feed-forward width 256
(PyTorch's default 2048 is 8x the embedding and slow on CPU), learned positional embeddings,
pre-norm layers, the output read at the last token (step t), early stopping on the validation
loss with patience ``patience`` epochs and the best weights restored.

Padding: a history that would reach before the episode start is left-padded with zero tokens
that are excluded from attention (``src_key_padding_mask``); the last token (step t) is always
real. Windows therefore never cross episode boundaries.
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import torch
from torch import nn
from tqdm.auto import tqdm

__all__ = ["TransformerConfig", "HistoryEncoder", "fit", "Normalizer"]


@dataclass
class TransformerConfig:
    """Architecture and optimisation settings (paper values as defaults).

    ``max_epochs``/``patience`` drive early stopping; ``max_seconds`` optionally caps wall time
    of one training run (checked between epochs) for reduced-budget benchmarks; ``seed`` seeds
    initialisation and batch order."""

    emb_dim: int = 128
    nhead: int = 8
    num_layers: int = 3
    dropout: float = 0.1
    dim_feedforward: int = 256
    history: int = 10
    lr: float = 1e-3
    batch_size: int = 128
    max_epochs: int = 30
    patience: int = 3
    max_seconds: float | None = None
    eval_batch_size: int = 2048
    seed: int = 0


class Normalizer:
    """Per-feature standardisation fitted on training data (std floor: constant features
    are only centred)."""

    def __init__(self, x: np.ndarray):
        x = np.asarray(x, dtype=np.float64).reshape(len(x), -1)
        self.mean = x.mean(axis=0)
        std = x.std(axis=0)
        self.std = np.where(std > 1e-6, std, 1.0)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return ((np.asarray(x, dtype=np.float64).reshape(len(x), -1) - self.mean) / self.std).astype(np.float32)

    def inverse(self, z: np.ndarray) -> np.ndarray:
        return (np.asarray(z, dtype=np.float64) * self.std + self.mean).astype(np.float32)

    def state_dict(self) -> dict:
        return {"mean": self.mean.tolist(), "std": self.std.tolist()}


class HistoryEncoder(nn.Module):
    """(B, K, F) token features + (B, K) padding mask → (B, emb) representation of step t."""

    def __init__(self, in_dim: int, cfg: TransformerConfig, extra_dim: int = 0):
        super().__init__()
        self.inp = nn.Linear(in_dim, cfg.emb_dim)
        # SAP_IS feature encoder for the policy's hidden activations (added to the token)
        self.extra = (
            nn.Sequential(nn.Linear(extra_dim, cfg.emb_dim), nn.ReLU(), nn.Linear(cfg.emb_dim, cfg.emb_dim))
            if extra_dim
            else None
        )
        self.pos = nn.Parameter(torch.randn(cfg.history, cfg.emb_dim) * 0.02)
        layer = nn.TransformerEncoderLayer(
            cfg.emb_dim, cfg.nhead, cfg.dim_feedforward, cfg.dropout, batch_first=True, norm_first=True
        )
        self.enc = nn.TransformerEncoder(layer, cfg.num_layers, enable_nested_tensor=False)
        self.norm = nn.LayerNorm(cfg.emb_dim)

    def forward(self, x: torch.Tensor, pad: torch.Tensor, extra: torch.Tensor | None = None) -> torch.Tensor:
        h = self.inp(x)
        if self.extra is not None:
            if extra is None:
                raise ValueError("this encoder was built with hidden-activation inputs (SAP_IS) but got none")
            h = h + self.extra(extra)
        h = h + self.pos[-x.shape[1] :]
        h = h * (~pad).unsqueeze(-1)
        h = self.enc(h, src_key_padding_mask=pad)
        return self.norm(h[:, -1])


def fit(
    model: nn.Module,
    loss_fn: Callable[[nn.Module, np.ndarray, str], torch.Tensor],
    n_train: int,
    n_val: int,
    cfg: TransformerConfig,
    progress: bool = False,
    desc: str = "train",
) -> dict:
    """Train ``model`` with Adam on mini-batches of sample indices.

    Args:
        loss_fn: ``loss_fn(model, idx, split)`` → mean loss over the batch ``idx`` of split
            ``"train"`` or ``"val"``.
    Returns:
        history dict (epoch train/val losses, best epoch, seconds, stop reason).
    """
    if n_train <= 0:
        raise ValueError("no training samples (empty training split or horizon longer than every episode)")
    if n_val <= 0:
        raise ValueError("no validation samples (empty validation split)")
    rng = np.random.default_rng(cfg.seed)
    opt = torch.optim.Adam(model.parameters(), lr=cfg.lr)
    best = math.inf
    best_state = copy.deepcopy(model.state_dict())
    best_epoch = -1
    hist = {"train_loss": [], "val_loss": [], "best_epoch": -1, "stop": "max_epochs"}
    t0 = time.perf_counter()
    bad = 0
    bar = None
    if progress:
        bar = tqdm(total=cfg.max_epochs, desc=desc, unit="epoch")
    for epoch in range(cfg.max_epochs):
        model.train()
        perm = rng.permutation(n_train)
        tot, cnt = 0.0, 0
        for s in range(0, n_train, cfg.batch_size):
            idx = perm[s : s + cfg.batch_size]
            loss = loss_fn(model, idx, "train")
            opt.zero_grad(set_to_none=True)
            loss.backward()
            nn.utils.clip_grad_norm_(model.parameters(), 1.0)
            opt.step()
            tot += float(loss.detach()) * len(idx)
            cnt += len(idx)
        model.eval()
        vt, vc = 0.0, 0
        with torch.no_grad():
            for s in range(0, n_val, cfg.eval_batch_size):
                idx = np.arange(s, min(n_val, s + cfg.eval_batch_size))
                vt += float(loss_fn(model, idx, "val")) * len(idx)
                vc += len(idx)
        vl = vt / vc
        hist["train_loss"].append(tot / cnt)
        hist["val_loss"].append(vl)
        if bar is not None:
            bar.update(1)
            bar.set_postfix(train=f"{tot / cnt:.4f}", val=f"{vl:.4f}")
        if vl < best - 1e-6:
            best, best_epoch, bad = vl, epoch, 0
            best_state = copy.deepcopy(model.state_dict())
        else:
            bad += 1
            if bad >= cfg.patience:
                hist["stop"] = "early_stopping"
                break
        if cfg.max_seconds is not None and time.perf_counter() - t0 > cfg.max_seconds:
            hist["stop"] = "max_seconds"
            break
    if bar is not None:
        bar.close()
    model.load_state_dict(best_state)
    model.eval()
    hist["best_epoch"] = best_epoch
    hist["best_val_loss"] = best
    hist["epochs"] = len(hist["val_loss"])
    hist["seconds"] = time.perf_counter() - t0
    return hist
