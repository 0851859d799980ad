"""Fault soak: a training killed with SIGKILL at random points K times, resumed each time.

    python benchmarks/faults.py --kills 10 --checkpoint-every 2048 --out results/faults

Runs ``forl-ma train`` on ``lunarlander_v0`` (PPO, one env, rollouts of ``--n-steps`` steps) in
a subprocess; after each start it waits until the run has reached a random step between its
current progress and two checkpoint intervals further, waits a random part of a rollout more,
and kills the process with SIGKILL; then it checks that ``forl-ma status`` says "dead" and
restarts with ``forl-ma train --resume``. After K kills the last resume runs to the end.

Reported per kill: the step of the last metrics row written before the kill, the checkpoint
the resume started from, and the steps lost (completed rollouts after that checkpoint; the
rollout in progress at the kill is lost too, at most ``--n-steps`` more). At the end: whether
the run finished with steps = target, metrics rows contiguous (one per rollout, no gap, no
repeat), the model loadable with ``num_timesteps`` = target and no temporary files left.
Writes ``faults.json`` into ``--out``.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

from forl_ma.runs.run_folder import latest_checkpoint, status
from forl_ma.runs.training import load_run
from forl_ma.utils import write_json_atomic


def _last_row_step(run: Path) -> int:
    try:
        rows = json.loads((run / "metrics.json").read_text())
    except (OSError, json.JSONDecodeError):
        return 0
    return int(rows[-1]["timesteps"]) if rows else 0


def _start(argv: list[str]) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "forl_ma.cli", *argv], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )


def soak(out: Path, kills: int, timesteps: int, every: int, n_steps: int, seed: int) -> dict:
    """Run the soak into ``out/run``; returns the per-kill table and the final checks."""
    rng = random.Random(seed)
    run = out / "run"
    if run.exists():
        shutil.rmtree(run)
    train_argv = [
        "train",
        "--method",
        "ppo",
        "--timesteps",
        str(timesteps),
        "--seed",
        str(seed),
        "--n-envs",
        "1",
        "--checkpoint-every",
        str(every),
        "--algo-kwargs",
        json.dumps({"n_steps": n_steps, "batch_size": 64, "n_epochs": 4}),
        "--out",
        str(run),
    ]
    rows, t_start = [], time.time()
    argv = train_argv
    for k in range(kills):
        t0 = time.time()
        progress = _last_row_step(run)
        proc = _start(argv)
        kill_at = progress + rng.randint(1, 2 * every)
        while proc.poll() is None and _last_row_step(run) < kill_at:
            time.sleep(0.02)
        if proc.poll() is not None:
            print(f"kill {k + 1}: the run finished before it could be killed (target too small)", file=sys.stderr)
            break
        time.sleep(rng.uniform(0.0, 1.0))  # somewhere inside the next rollout
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        last_row = _last_row_step(run)
        ckpt = latest_checkpoint(run)
        ckpt_step = int(ckpt.name) if ckpt is not None else 0
        rows.append(
            {
                "kill": k + 1,
                "killed_after_step": last_row,
                "resumed_from": ckpt_step,
                "steps_lost": last_row - ckpt_step,
                "status_after_kill": status(run),
                "wall_s": round(time.time() - t0, 1),
            }
        )
        r = rows[-1]
        print(
            f"kill {r['kill']:>2}: last row {r['killed_after_step']:>6}  checkpoint {r['resumed_from']:>6}  "
            f"lost {r['steps_lost']:>5} (+ rollout in progress ≤ {n_steps})  status {r['status_after_kill']}",
            flush=True,
        )
        argv = ["train", "--resume", str(run)]
    final = subprocess.run([sys.executable, "-m", "forl_ma.cli", *argv], capture_output=True, text=True)
    metrics = json.loads((run / "metrics.json").read_text())
    steps = [int(m["timesteps"]) for m in metrics]
    _, model = load_run(run)
    record = json.loads((run / "run.json").read_text())
    target = record.get("target_timesteps")
    checks = {
        "final_exit_code": final.returncode,
        "status": status(run),
        "target_timesteps": target,
        "run_json_timesteps": record.get("timesteps"),
        "model_num_timesteps": int(model.num_timesteps),
        "metrics_rows": len(steps),
        "metrics_contiguous": steps == list(range(n_steps, int(target) + 1, n_steps)),
        "temporary_files": [str(p) for p in run.rglob("*") if p.name.endswith(".tmp")],
        "max_steps_lost": max((r["steps_lost"] for r in rows), default=0),
        "all_dead_after_kill": all(r["status_after_kill"] == "dead" for r in rows),
        "starts": len(record.get("starts", [])),
        "wall_s": round(time.time() - t_start, 1),
    }
    checks["complete"] = (
        checks["status"] == "finished"
        and checks["final_exit_code"] == 0
        and checks["model_num_timesteps"] == target == checks["run_json_timesteps"]
        and checks["metrics_contiguous"]
        and not checks["temporary_files"]
        and checks["max_steps_lost"] <= every
        and checks["all_dead_after_kill"]
    )
    return {
        "kills": rows,
        "checks": checks,
        "settings": {
            "timesteps": timesteps,
            "checkpoint_every": every,
            "n_steps": n_steps,
            "seed": seed,
            "kills": kills,
        },
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--kills", type=int, default=10, help="K: SIGKILLs, each followed by a resume")
    p.add_argument("--timesteps", type=int, default=None, help="target steps (default enough for K kills)")
    p.add_argument("--checkpoint-every", type=int, default=2048)
    p.add_argument("--n-steps", type=int, default=512, help="PPO rollout length (one env)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="results/faults")
    a = p.parse_args(argv)
    timesteps = a.timesteps or (a.kills + 2) * 2 * a.checkpoint_every
    timesteps = -(-timesteps // a.n_steps) * a.n_steps
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    result = soak(out, a.kills, timesteps, a.checkpoint_every, a.n_steps, a.seed)
    result["uptime"] = os.popen("uptime").read().strip()
    write_json_atomic(out / "faults.json", result)
    c = result["checks"]
    print(
        f"\nfinal: status {c['status']}, steps {c['model_num_timesteps']}/{c['target_timesteps']}, "
        f"{c['metrics_rows']} metrics rows (contiguous: {c['metrics_contiguous']}), temporary files: "
        f"{len(c['temporary_files'])}, max steps lost per kill {c['max_steps_lost']} (interval {a.checkpoint_every}), "
        f"{c['starts']} starts, {c['wall_s']} s  -> {'COMPLETE' if c['complete'] else 'INCOMPLETE'}"
    )
    print(f"uptime: {result['uptime']}\nwritten to {out / 'faults.json'}")
    return 0 if c["complete"] else 1


if __name__ == "__main__":
    raise SystemExit(main())
