#!/usr/bin/env bash
# The commands that made the checkpoints in this folder (run from the repository root with the
# project's venv active; about 10 minutes on 2 idle cores). `forl-ma demo --train` runs the
# same settings through the Python API. The settings match benchmarks/glosa.py's seed-0 runs.
# (The checkpoints were made with forl-ma 0.1, whose finetune took GLOSA as
# --env-kwargs '{"glosa": {...}}'; that form is still read and means the same as --glosa.)
set -euo pipefail
HERE=forl_ma/checkpoints/intersection_v0
ENV_KW='{"episode_seconds": 1200, "reward_scale": 0.01}'
ALGO_KW='{"n_steps": 512, "batch_size": 128, "n_epochs": 5, "gamma": 0.99, "learning_rate": 0.0003}'
GLOSA='{"penetration": 1.0, "range_m": 250.0, "v_min": 5.0, "a_max": 2.0, "horizon_s": 60.0}'
rm -rf "$HERE/ppo" "$HERE/forl5" "$HERE/forl5_glosa_ft"
forl-ma train --env intersection_v0 --env-kwargs "$ENV_KW" --method ppo --timesteps 50000 --seed 0 \
    --algo-kwargs "$ALGO_KW" --out "$HERE/ppo"
forl-ma train --env intersection_v0 --env-kwargs "$ENV_KW" --method rc+lc -L 5 --kappa 0.1 --lam 0.5 --beta 1.0 \
    --timesteps 50000 --seed 0 --algo-kwargs "$ALGO_KW" --out "$HERE/forl5"
forl-ma finetune "$HERE/forl5" --glosa "$GLOSA" --timesteps 20000 --out "$HERE/forl5_glosa_ft"
rm -rf "$HERE"/*/tb  # TensorBoard logs stay out of the package
