"""World-model unrolling (WMU, paper appendix B).

Dynamics model: the Transformer of :mod:`~forl_ma.probes.transformer` on the last K = 10
tokens (S_j, A_j), j = t-9..t, predicting S_{t+1}. It outputs the standardised *change*
S_{t+1} - S_t (a residual parameterisation of the same predictor) and is trained with MSE on
standardised next states (training-split statistics), on every step whose successor lies in
the same episode.

Forecast at a test step t (appendix B): Â_t = π(S̃_t) on the real observation (for a
deterministic recording this is the recorded A_t); then for k = 1..h-1: ŝ_{t+k} = f(history),
Â_{t+k} = π(ŝ_{t+k}), append (ŝ_{t+k}, Â_{t+k}) to the virtual history (dropping the oldest
token) and repeat. The policy is queried in mode (deterministic).

FoRL policies: the policy's input is ŝ ⊕ feedback, and the feedback of imagined step t+k is
built from the forecasts the policy itself announced at imagined step t+k-1 (at k = 1 from its
real announcement at t), with the same encoding as the wrapper (eq. 7: one-hot per slot,
raw values for continuous actions); the encoding is checked against the recorded observations
before unrolling. Multi-agent envs: each agent has its own dynamics model of its own
observation given its own actions; other agents are part of the (learned) environment.

Policies that are not functions of the observation (``markov = False``, e.g. a fixed-time plan
driven by its clock) cannot be unrolled: :func:`wmu_supported` says why, and the report marks
WMU as skipped with that reason.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from forl_ma.forl.layout import ActionLayout, PrimitiveAction
from forl_ma.probes.dataset import AgentTrajectories, history_index
from forl_ma.probes.metrics import acc_seq, err_seq, future_windows, valid_starts
from forl_ma.probes.policies import ProbePolicy
from forl_ma.probes.transformer import HistoryEncoder, Normalizer, TransformerConfig, fit

__all__ = ["WMU", "wmu_supported"]


def wmu_supported(policy) -> tuple[bool, str]:
    """(True, "") if WMU can query ``policy`` on imagined observations, else (False, reason)."""
    if policy is None:
        return False, "no policy callable on observations was given"
    if not isinstance(policy, ProbePolicy):
        return False, f"{type(policy).__name__} is not a ProbePolicy"
    if not policy.markov:
        return False, f"policy {policy.name!r} is not a function of the observation ({policy.non_markov_reason})"
    return True, ""


def _action_features(actions: np.ndarray, spec: PrimitiveAction) -> np.ndarray:
    if spec.discrete:
        a = np.asarray(actions, dtype=np.int64)
        out = np.zeros((len(a), spec.n), dtype=np.float32)
        out[np.arange(len(a)), a] = 1.0
        return out
    return np.asarray(actions, dtype=np.float32).reshape(len(actions), -1)


class _DynNet(nn.Module):
    def __init__(self, in_dim, out_dim, cfg):
        super().__init__()
        self.enc = HistoryEncoder(in_dim, cfg)
        self.head = nn.Linear(cfg.emb_dim, out_dim)

    def forward(self, x, pad):
        return self.head(self.enc(x, pad))


class WMU:
    """World-model unrolling forecaster for one agent.

    Args:
        spec: primitive action space of the agent.
        horizons: horizons to report; unrolls max(horizons) - 1 imagined steps.
        forl: ``None`` for a plain policy, else ``{"horizon": L, "feedback": bool}`` of the
            FoRL wrapper the policy was trained in (its input is then ŝ ⊕ feedback).
    """

    def __init__(
        self, spec: PrimitiveAction, horizons=(2, 5, 10), cfg: TransformerConfig | None = None, forl: dict | None = None
    ):
        self.spec = spec
        self.horizons = sorted(int(h) for h in horizons)
        self.h_max = self.horizons[-1]
        self.cfg = cfg or TransformerConfig()
        self.forl = forl
        #: the FoRL policy's action layout (split of its output, eq. 7 feedback); None for plain policies
        self.layout = ActionLayout(spec, int(forl["horizon"])) if forl is not None else None
        self.net: _DynNet | None = None
        self.history: dict = {}

    # ----------------------------------------------------------------- training
    def _tensors(self, tr: AgentTrajectories):
        s = self.s_norm(tr.obs)
        a = _action_features(tr.actions, self.spec)
        feats = torch.from_numpy(np.concatenate([s, a], axis=1))
        n = len(tr)
        nxt = np.arange(n - 1)
        starts = nxt[tr.episode[nxt] == tr.episode[nxt + 1]]
        hist = torch.from_numpy(history_index(tr.episode, starts, self.cfg.history))
        target = torch.from_numpy(s[starts + 1] - s[starts])
        return feats, hist, target

    def fit(self, train: AgentTrajectories, val: AgentTrajectories, progress: bool = False) -> dict:
        """Train the dynamics model (MSE on the standardised next state) with early stopping."""
        train.require_nonempty("training split")
        val.require_nonempty("validation split")
        torch.manual_seed(self.cfg.seed)
        self.obs_dim = train.obs.shape[1]
        self.s_norm = Normalizer(train.obs)
        data = {"train": self._tensors(train), "val": self._tensors(val)}
        for k, (_, hist, _) in data.items():
            if len(hist) == 0:
                raise ValueError(f"WMU: the {k} split has no step with a successor in the same episode")
        in_dim = data["train"][0].shape[1]
        self.net = _DynNet(in_dim, self.obs_dim, self.cfg)

        def loss_fn(model, idx, split):
            feats, hist, target = data[split]
            it = torch.as_tensor(idx, dtype=torch.long)
            h = hist[it]
            pad = h < 0
            x = feats[h.clamp(min=0)]
            return ((model(x, pad) - target[it]) ** 2).mean()

        self.history = fit(
            self.net, loss_fn, len(data["train"][1]), len(data["val"][1]), self.cfg, progress=progress, desc="WMU"
        )
        return self.history

    # ----------------------------------------------------------------- unrolling
    def _policy_step(self, policy: ProbePolicy, obs_raw: np.ndarray, prev_fc: np.ndarray | None):
        """Query the policy on a batch of env observations; returns (executed, forecasts|None)."""
        layout = self.layout
        if layout is not None:
            inp = obs_raw
            if self.forl.get("feedback", True):
                if prev_fc is None:  # a fresh episode: all-zero feedback
                    fb = np.zeros((len(obs_raw), layout.feedback_size), np.float32)
                else:
                    fb = layout.encode_feedback_batch(prev_fc)
                inp = np.concatenate([obs_raw, fb], axis=1)
            act = np.asarray(policy.act(inp.astype(np.float32)).actions).reshape(len(obs_raw), -1)
            executed, forecasts = layout.split_batch(act)
            dtype = np.int64 if layout.discrete else np.float32
            return executed.astype(dtype), forecasts.astype(dtype)
        act = np.asarray(policy.act(obs_raw.astype(np.float32)).actions)
        if self.spec.discrete:
            return act.reshape(len(obs_raw)).astype(np.int64), None
        return act.reshape(len(obs_raw), self.spec.dim).astype(np.float32), None

    def check_feedback(self, data: AgentTrajectories, max_rows: int = 2000) -> None:
        """Verify that the feedback encoding used in imagination reproduces the recorded one."""
        if self.forl is None or not self.forl.get("feedback", True):
            return
        if data.policy_obs is None or data.forecasts is None:
            raise ValueError("WMU for a FoRL policy needs recorded policy_obs and forecasts")
        L = int(self.forl["horizon"])
        if data.forecasts.shape[1] != L:
            raise ValueError(
                f"WMU: the FoRL feedback encoding does not match the recorded observations "
                f"(announcements have length {data.forecasts.shape[1]}, configured horizon L={L})"
            )
        n = min(len(data), max_rows)
        i = np.arange(1, n)
        i = i[data.episode[i] == data.episode[i - 1]]
        if i.size == 0:
            return
        fb = self.layout.encode_feedback_batch(data.forecasts[i - 1, 1:])
        rec = data.policy_obs[i, data.obs.shape[1] :]
        if rec.shape != fb.shape or not np.allclose(rec, fb, atol=1e-5):
            raise ValueError(
                "WMU: the FoRL feedback encoding does not match the recorded observations "
                f"(recorded feedback shape {rec.shape}, rebuilt {fb.shape})"
            )

    def forecast(self, data: AgentTrajectories, policy: ProbePolicy, starts: np.ndarray | None = None) -> np.ndarray:
        """Unrolled forecasts (Â_t, ..., Â_{t+h_max-1}) for each step index in ``starts``."""
        if self.net is None:
            raise RuntimeError("WMU.forecast called before fit")
        ok, why = wmu_supported(policy)
        if not ok:
            raise ValueError(f"WMU cannot unroll this policy: {why}")
        data.require_nonempty("evaluation split")
        if data.obs.shape[1] != self.obs_dim:
            raise ValueError(
                f"observation dimension {data.obs.shape[1]} does not match the trained WMU ({self.obs_dim})"
            )
        self.check_feedback(data)
        starts = np.arange(len(data)) if starts is None else np.asarray(starts, dtype=np.int64)
        s_all = self.s_norm(data.obs)
        a_all = _action_features(data.actions, self.spec)
        real_inp = data.policy_obs if (self.forl is not None and data.policy_obs is not None) else data.obs
        K = self.cfg.history
        outs = []
        self.net.eval()
        for b in range(0, len(starts), self.cfg.eval_batch_size):
            idx = starts[b : b + self.cfg.eval_batch_size]
            hist = history_index(data.episode, idx, K)
            pad = hist < 0
            hc = np.where(pad, 0, hist)
            xs = s_all[hc] * (~pad)[..., None]
            xa = a_all[hc] * (~pad)[..., None]
            # A_t: the policy on the real observation S̃_t
            act = np.asarray(policy.act(np.asarray(real_inp[idx], dtype=np.float32)).actions)
            if self.layout is not None:
                a_t, fc = self.layout.split_batch(act.reshape(len(idx), -1))
            else:
                a_t, fc = act.reshape(len(idx), -1) if not self.spec.discrete else act.reshape(len(idx)), None
            preds = [a_t.astype(np.int64) if self.spec.discrete else a_t.astype(np.float32)]
            xa[:, -1] = _action_features(preds[0], self.spec)
            for _ in range(1, self.h_max):
                with torch.no_grad():
                    x = torch.from_numpy(np.concatenate([xs, xa], axis=2).astype(np.float32))
                    delta = self.net(x, torch.from_numpy(pad)).numpy()
                s_next = xs[:, -1] + delta
                a_next, fc = self._policy_step(policy, self.s_norm.inverse(s_next), fc)
                preds.append(a_next)
                xs = np.concatenate([xs[:, 1:], s_next[:, None]], axis=1)
                xa = np.concatenate([xa[:, 1:], _action_features(a_next, self.spec)[:, None]], axis=1)
                pad = np.concatenate([pad[:, 1:], np.zeros((len(idx), 1), bool)], axis=1)
            outs.append(np.stack(preds, axis=1))
        return np.concatenate(outs)

    def evaluate(self, data: AgentTrajectories, policy: ProbePolicy, horizons=None) -> dict[int, float]:
        """Acc_seq(h) (discrete) or Err_seq(h) (continuous) of the unrolled forecasts."""
        horizons = self.horizons if horizons is None else [int(h) for h in horizons]
        if max(horizons) > self.h_max:
            raise ValueError(f"horizon {max(horizons)} exceeds the unrolled horizon {self.h_max}")
        base = valid_starts(data.episode, min(horizons))
        pred = self.forecast(data, policy, base)
        pos = np.full(len(data), -1, dtype=np.int64)
        pos[base] = np.arange(len(base))
        res = {}
        for h in horizons:
            st = valid_starts(data.episode, h)
            p = pred[pos[st], :h]
            a = future_windows(np.asarray(data.actions), st, h)
            res[h] = acc_seq(p, a) if self.spec.discrete else err_seq(p, a)
        return res
