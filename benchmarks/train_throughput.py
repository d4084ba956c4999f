"""Frames/s of the whole training loop and the share spent in collection, GAE and updates.

Runs a few iterations of ``navrl-train`` (the authors' PPO constants by default: 64 envs x 128
steps per iteration, minibatch 1024, 2 epochs), drops the first (compilation), prints a table and
writes JSON.

    python benchmarks/train_throughput.py
    python benchmarks/train_throughput.py --overrides algo=ppo_tuned collector.envs_per_worker=32
"""

from __future__ import annotations

import argparse
import json
import platform
import tempfile
from pathlib import Path

import torch

from navrl.config import load, to_train_config
from navrl.machine import describe_machine, machine_facts
from navrl.training import Trainer


def main() -> None:
    """Runs the loop, prints a table and writes JSON."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    parser.add_argument("--iterations", type=int, default=6)
    parser.add_argument("--overrides", nargs="*", default=[])
    parser.add_argument("--out", default="benchmarks/results/train_throughput.json")
    args = parser.parse_args()
    overrides = [f"iterations={args.iterations}", "logger=none", "eval_episodes=4", *args.overrides]
    cfg = to_train_config(load("train.yaml", overrides))
    with tempfile.TemporaryDirectory() as tmp:
        trainer = Trainer(cfg, tmp)
        trainer.run()
    steady = trainer.history[1:] or trainer.history
    frames = sum(cfg.frames_per_iteration for _ in steady)
    parts = {k: sum(h[f"time/{k}_s"] for h in steady) for k in ("collect", "gae", "update")}
    wall = sum(parts.values())
    row = {
        "overrides": overrides,
        "frames_per_iteration": cfg.frames_per_iteration,
        "iterations_timed": len(steady),
        "frames_per_s": frames / wall,
        "share": {k: v / wall for k, v in parts.items()},
        "seconds_per_iteration": wall / len(steady),
    }
    print(f"{'frames/iter':>11} {'frames/s':>9} {'s/iter':>7} {'collect':>8} {'gae':>6} {'update':>7}")
    share = row["share"]
    print(
        f"{row['frames_per_iteration']:>11} {row['frames_per_s']:>9,.0f} "
        f"{row['seconds_per_iteration']:>7.2f} {share['collect']:>8.0%} {share['gae']:>6.0%} "
        f"{share['update']:>7.0%}"
    )
    meta = {
        "torch": torch.__version__,
        "threads": torch.get_num_threads(),
        "machine": platform.machine(),
        "machine_facts": machine_facts(),
    }
    print(f"machine: {describe_machine(meta['machine_facts'])}")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"meta": meta, "results": [row]}, indent=2))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
