"""How large is Loss Conditioning's gradient next to PPO's? (the λ question of eq. 10)

Trains FoRL-PPO (RC+LC) briefly on a third-party env (default: the pursuit of
``third_party_learning.py``) and, on the first minibatch of every update, measures over the
policy network's parameters (``mlp_extractor.policy_net`` and ``action_net``; the value network
has its own) the gradient norm of PPO's loss (policy-gradient loss + entropy bonus; the value
loss does not reach these parameters) and of L_forecast (eq. 9, λ = 1). Prints the means and
the ratio ‖λ ∇L_forecast‖ / ‖∇L_PPO‖ for the chosen λ.

    python benchmarks/lc_gradient_norms.py --steps 8192 --lam 0.5
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch as th

sys.path.insert(0, str(Path(__file__).resolve().parent))
from third_party_learning import PURSUIT_SMALL, ImportedEnv  # noqa: E402

from forl_ma.agents.forl_ppo import FoRLPPO  # noqa: E402
from forl_ma.agents.loss_conditioning import forecast_loss  # noqa: E402
from forl_ma.agents.vec_env import ParallelVecEnv  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--env", default="pettingzoo.sisl.pursuit_v6")
    p.add_argument("--steps", type=int, default=8192)
    p.add_argument("--lam", type=float, default=0.5)
    p.add_argument("--horizon", type=int, default=5)
    p.add_argument("--kappa", type=float, default=0.005)
    a = p.parse_args(argv)
    th.set_num_threads(1)
    records: list[tuple[float, float, float, float]] = []
    original = FoRLPPO._add_forecast_loss

    def measured(self, loss, rollout_data, distribution, stats):
        if not stats["entropy_executed"]:  # the first minibatch of this update
            params = [
                q
                for n, q in self.policy.named_parameters()
                if q.requires_grad and ("policy_net" in n or "action_net" in n)
            ]
            lc, _ = forecast_loss(
                distribution, rollout_data.forecast_targets, rollout_data.forecast_mask, self.layout, self.forecast_beta
            )
            g_ppo = th.autograd.grad(loss, params, retain_graph=True, allow_unused=True)
            g_lc = th.autograd.grad(lc, params, retain_graph=True, allow_unused=True)

            def norm(gs):
                return float(th.sqrt(sum((g**2).sum() for g in gs if g is not None)))

            records.append((float(loss), float(lc), norm(g_ppo), norm(g_lc)))
        return original(self, loss, rollout_data, distribution, stats)

    FoRLPPO._add_forecast_loss = measured
    factory = ImportedEnv(a.env, PURSUIT_SMALL, dict(horizon=a.horizon, kappa=a.kappa))
    venv = ParallelVecEnv([factory] * 4)
    venv.seed(0)
    model = FoRLPPO(
        "MlpPolicy",
        venv,
        horizon=a.horizon,
        lam=a.lam,
        seed=0,
        n_steps=256,
        batch_size=256,
        n_epochs=10,
        ent_coef=0.01,
        policy_kwargs=dict(net_arch=[64, 64]),
    )
    model.learn(a.steps)
    venv.close()
    r = np.array(records)
    print(f"updates measured: {len(r)}")
    print(f"L_forecast (λ = 1) {r[:, 1].mean():.3f}")
    print(f"‖∇ PPO loss‖ on the policy network {r[:, 2].mean():.4f}; ‖∇ L_forecast‖ {r[:, 3].mean():.4f}")
    print(f"ratio ‖λ ∇L_forecast‖ / ‖∇ PPO‖ at λ = {a.lam}: {a.lam * r[:, 3].mean() / r[:, 2].mean():.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
