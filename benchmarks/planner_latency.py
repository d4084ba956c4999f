"""Latency of the sampling planners beside a navigator policy, per control step.

Times one forward of ``lidar_planner`` (the LIDAR-only planner: its perception alone and the
whole step), ``lidar_guard`` (it filtering the shipped student's command), ``oracle`` (the same
planner on the simulator's exact state) and a navigator policy's deterministic command, on real
observations of the chasing game (rows stepped with the straight controller, so scans hold
people at all ranges), for batch sizes of one robot and of an evaluation cell. The policy is
the reference: the ratios in the table are against it in the same run.

    python benchmarks/planner_latency.py               # table + benchmarks/results/planner_latency.json
    python benchmarks/planner_latency.py --batch 1 --batch 64 --steps 50 --threads 2
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

import numpy as np
import torch

import navrl
from navrl.baselines import make_controller
from navrl.evaluation.controllers import build_controller
from navrl.machine import machine_facts

RESULTS = Path(__file__).resolve().parent / "results" / "planner_latency.json"


def observed_rows(batch: int, adversaries: int, seed: int, warm_steps: int = 15):
    """A chasing env of ``batch`` rows stepped ``warm_steps`` times (straight robot, lead
    adversaries at tau 1): tensordicts whose scans and state hold people near the robot."""
    from navrl.game.scripted import ScriptedAdversary

    env = navrl.make_env(
        "chasing",
        num_envs=batch,
        compile=False,
        **{"scenario.n_adversaries": adversaries, "scenario.tau": 1.0},
    )
    torch.manual_seed(seed)
    td = env.reset()
    straight = make_controller("straight", env.cfg)
    lead = ScriptedAdversary(env.cfg.env, 1, "lead")
    frames = []
    for _ in range(warm_steps):
        td = env.step(lead(straight(td)))["next"]
        frames.append(td.clone())
    return env, frames


def time_calls(fn, inputs, warmup: int) -> dict[str, float]:
    """Median, p90 and mean latency (ms) of ``fn`` over ``inputs`` (cycled), after ``warmup`` calls."""
    samples = []
    for i in range(warmup + len(inputs)):
        td = inputs[i % len(inputs)].clone()
        t0 = time.perf_counter()
        fn(td)
        if i >= warmup:
            samples.append(time.perf_counter() - t0)
    ms = np.asarray(samples) * 1e3
    return {
        "median_ms": float(np.median(ms)),
        "p90_ms": float(np.percentile(ms, 90)),
        "mean_ms": float(ms.mean()),
    }


def main() -> None:
    """Times every controller at each batch size; prints the table, writes the JSON unless --no-save."""
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--batch", type=int, action="append", help="rows per call (default: 1 and 200)")
    parser.add_argument("--steps", type=int, default=30, help="timed calls per controller and batch")
    parser.add_argument("--warmup", type=int, default=3)
    parser.add_argument("--adversaries", type=int, default=3)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--policy", default="navrl_robust_dagger", help="the reference navigator policy")
    parser.add_argument("--no-save", action="store_true")
    args = parser.parse_args()
    if args.steps < 1 or args.warmup < 0 or args.adversaries < 1 or args.threads < 1:
        parser.error("--steps, --adversaries and --threads must be >= 1, --warmup >= 0")
    batches = args.batch or [1, 200]
    if min(batches) < 1:
        parser.error("--batch must be >= 1")
    torch.set_num_threads(args.threads)
    results = {}
    for batch in batches:
        env, frames = observed_rows(batch, args.adversaries, seed=0)
        planner = make_controller("lidar_planner", env.cfg)
        oracle = make_controller("oracle", env.cfg)
        policy = build_controller(args.policy, env.cfg)
        guard = build_controller("lidar_guard", env.cfg)
        obs = planner.in_keys

        def perception(td, planner=planner):
            o = td["navigator", "observation"]
            return planner.robot_frame_state(
                o["lidar"].flatten(0, -3), o["goal_polar"].flatten(0, -2), o["velocity"].flatten(0, -2)
            )

        seen = [td.select(*obs) for td in frames]
        inputs = [seen[i % len(seen)] for i in range(args.steps)]
        rows = {
            "policy": time_calls(policy, inputs, args.warmup),
            "lidar_planner": time_calls(planner, inputs, args.warmup),
            "lidar_planner perception": time_calls(perception, inputs, args.warmup),
            "lidar_guard": time_calls(guard, inputs, args.warmup),
            "oracle": time_calls(oracle, [frames[i % len(frames)] for i in range(args.steps)], args.warmup),
        }
        results[str(batch)] = rows
    print(f"one control step, {args.threads} thread(s), {args.steps} calls, {args.adversaries} adversaries")
    print(f"{'batch':>6} {'controller':<26} {'median ms':>10} {'p90 ms':>8} {'ms/row':>8} {'x policy':>9}")
    for batch, rows in results.items():
        ref = rows["policy"]["median_ms"]
        for name, r in rows.items():
            per_row = r["median_ms"] / int(batch)
            print(f"{batch:>6} {name:<26} {r['median_ms']:>10.2f} {r['p90_ms']:>8.2f} {per_row:>8.3f} "
                  f"{r['median_ms'] / ref:>9.1f}")  # fmt: skip
    if not args.no_save:
        RESULTS.parent.mkdir(parents=True, exist_ok=True)
        record = {
            "benchmark": "planner_latency",
            "machine": {
                "platform": platform.platform(),
                "python": platform.python_version(),
                "torch": torch.__version__,
                "threads": torch.get_num_threads(),
                "load_average_1min": os.getloadavg()[0],  # other work on the machine skews the figures
                **machine_facts(),
            },
            "steps": args.steps,
            "adversaries": args.adversaries,
            "policy": args.policy,
            "results": results,
        }
        RESULTS.write_text(json.dumps(record, indent=2) + "\n")
        print(f"wrote {RESULTS}")


if __name__ == "__main__":
    main()
