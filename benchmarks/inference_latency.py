"""Latency of one control step on the robot side: raw LaserScan + odometry + goal -> (v, omega).

Times :meth:`navrl.deploy.ScanController.step` (clean and resample the scan, push the frame stack,
goal to polar, the policy, speed scaling and clamps) on 1 CPU thread with the navigator policy run
by PyTorch eager, TorchScript and onnxruntime, and the policy call alone; then onnxruntime's step
with the LIDAR guard (``deploy.guard=lidar_guard``). Uses a shipped policy if
``--policy`` names one, else a randomly initialised Fig. 2 navigator (latency does not depend on the
weights). Target: <= 1 ms per step (the robot's budget is 20 ms at 50 Hz on a Raspberry Pi 3).

    python benchmarks/inference_latency.py                 # table + benchmarks/results/inference_latency.json
    python benchmarks/inference_latency.py --steps 500 --beams 720
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

import navrl
from navrl.config.deploy_schema import DeployConfig
from navrl.deploy.controller import Odometry2D, ScanController
from navrl.deploy.export import example_inputs, export_navigator, meta_from_game
from navrl.deploy.policy import DeterministicNavigator
from navrl.deploy.runtime import OnnxRunner, TorchRunner, load_torchscript
from navrl.machine import machine_facts
from navrl.models.builders import make_navigator_actor
from navrl.training.pretrained import load_policy

RESULTS = Path(__file__).resolve().parent / "results" / "inference_latency.json"


def lds_scans(n: int, beams: int, seed: int) -> list[np.ndarray]:
    """``n`` LDS-01-like raw scans [beams] m: ranges in [0.12, 5] m, some 0 (no echo) and inf."""
    rng = np.random.default_rng(seed)
    scans = rng.uniform(0.12, 5.0, size=(n, beams)).astype(np.float32)
    scans[rng.random((n, beams)) < 0.1] = 0.0
    scans[rng.random((n, beams)) < 0.05] = np.inf
    return list(scans)


def percentiles(samples: list[float]) -> dict[str, float]:
    """Median, p90, p99 and mean of latencies in seconds, as ms."""
    ms = np.asarray(samples) * 1e3
    return {
        "median_ms": float(np.median(ms)),
        "p90_ms": float(np.percentile(ms, 90)),
        "p99_ms": float(np.percentile(ms, 99)),
        "mean_ms": float(ms.mean()),
    }


def time_backend(ctl: ScanController, scans: list[np.ndarray], beams: int, warmup: int) -> dict:
    """Per-step latency of the controller (scan + command) and of the policy call alone."""
    increment = 2 * math.pi / beams
    odom = Odometry2D(0.5, -0.2, 0.3, 0.2, 0.1)
    goal = (4.0, 2.0)
    step, policy = [], []
    for i, scan in enumerate(scans):
        t0 = time.perf_counter()
        ctl.step(scan, -math.pi, increment, 0.2 * i, odom, goal)
        t1 = time.perf_counter()
        if i >= warmup:
            step.append(t1 - t0)
    obs = ctl.observation(odom, goal)
    for i in range(len(scans)):
        t0 = time.perf_counter()
        ctl.policy(*obs)
        if i >= warmup:
            policy.append(time.perf_counter() - t0)
    return {"step": percentiles(step), "policy": percentiles(policy)}


def main() -> None:
    """Runs every backend and prints the table; writes the JSON unless --no-save."""
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--warmup", type=int, default=100)
    parser.add_argument("--beams", type=int, default=360, help="raw scan beams (LDS-01: 360)")
    parser.add_argument("--policy", default=None, help="shipped policy name or policy.pt (default: random)")
    parser.add_argument("--guard-steps", type=int, default=300, help="steps timed with deploy.guard")
    parser.add_argument("--no-save", action="store_true")
    args = parser.parse_args()
    torch.set_num_threads(1)
    torch.manual_seed(0)
    if args.policy:
        actors, cfg = load_policy(args.policy)
        actor, meta = actors["navigator_actor"], meta_from_game(cfg.game(), cfg.name, args.policy)
    else:
        env = navrl.make_env("crossing", num_envs=1, compile=False)
        actor = make_navigator_actor(env.full_observation_spec, env.full_action_spec)
        meta = meta_from_game(env.cfg, "random Fig. 2 navigator")
    scans = lds_scans(args.steps + args.warmup, args.beams, seed=0)
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        paths = export_navigator(actor, meta, tmp)
        runners = {
            "pytorch_eager": TorchRunner(DeterministicNavigator.from_actor(actor)),
            "torchscript": TorchRunner(load_torchscript(paths["torchscript"])),
            "onnxruntime": OnnxRunner(paths["onnx"], threads=1),
        }
        reference = runners["pytorch_eager"](*example_inputs(meta, 4, torch.Generator().manual_seed(0)))
        for name, runner in runners.items():
            check = runner(*example_inputs(meta, 4, torch.Generator().manual_seed(0)))
            diff = float((check - reference).abs().max())
            ctl = ScanController(runner, meta, DeployConfig())
            results[name] = time_backend(ctl, scans, args.beams, args.warmup) | {
                "max_abs_diff_vs_eager": diff
            }
        # The same step with the LIDAR guard filtering the policy (deploy.guard): its planner is
        # the cost, so fewer steps suffice; the scans' random ranges hold many segments (a crowd).
        guarded = ScanController(runners["onnxruntime"], meta, DeployConfig(guard="lidar_guard"))
        few = scans[: args.guard_steps + args.warmup]
        results["onnxruntime+lidar_guard"] = time_backend(guarded, few, args.beams, args.warmup)
    print(f"one control step (scan {args.beams} beams -> 360, policy, clamps), 1 thread, {args.steps} steps")
    print(f"{'backend':<15} {'median ms':>10} {'p90 ms':>8} {'p99 ms':>8} | {'policy median ms':>16}")
    for name, r in results.items():
        s, p = r["step"], r["policy"]["median_ms"]
        print(f"{name:<15} {s['median_ms']:>10.3f} {s['p90_ms']:>8.3f} {s['p99_ms']:>8.3f} | {p:>16.3f}")
    if not args.no_save:
        RESULTS.parent.mkdir(parents=True, exist_ok=True)
        record = {
            "benchmark": "inference_latency",
            "machine": {
                "platform": platform.platform(),
                "processor": platform.processor(),
                "python": platform.python_version(),
                "torch": torch.__version__,
                "threads": torch.get_num_threads(),
                "load_average_1min": os.getloadavg()[0],  # other work on the machine skews the tails
                **machine_facts(),
            },
            "steps": args.steps,
            "raw_beams": args.beams,
            "policy": args.policy or "random",
            "results": results,
        }
        RESULTS.write_text(json.dumps(record, indent=2) + "\n")
        print(f"wrote {RESULTS}")


if __name__ == "__main__":
    main()
