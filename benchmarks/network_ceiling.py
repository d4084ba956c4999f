"""The ceiling the Fig. 2 networks put on training frames/s: forward + backward of the navigator's
actor and critic towers alone, on minibatches of the paper's size, with nothing else in the loop.

At the paper constants (64 envs x 128 steps per iteration, minibatch 1024, 2 epochs) every frame
goes through both towers' forward and backward twice, so even with free collection, GAE, losses,
adversaries and optimiser steps, the loop cannot exceed

    ceiling frames/s = frames_per_iteration / (epochs * minibatches * t(actor + critic fwd+bwd)).

    python benchmarks/network_ceiling.py                  # fp32 and bf16, table + JSON
    python benchmarks/network_ceiling.py --threads 1 --repeats 20
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import platform
import time
from pathlib import Path

import torch

from navrl.config import load, to_train_config
from navrl.game import NavigationGame
from navrl.models.builders import make_navigator_actor, make_navigator_critic

RESULTS = Path(__file__).resolve().parent / "results" / "network_ceiling.json"
NAV = "navigator"


def towers_step_seconds(precision: str, minibatch: int, repeats: int, overrides: list[str]) -> float:
    """Median seconds of one actor + critic forward/backward on ``minibatch`` observations."""
    cfg = to_train_config(
        load("train.yaml", ["env.compile=false", f"model.precision={precision}", *overrides])
    )
    env = NavigationGame(dataclasses.replace(cfg.game(), num_envs=minibatch))
    obs, act = env.full_observation_spec, env.full_action_spec
    actor, critic = make_navigator_actor(obs, act, cfg.model), make_navigator_critic(obs, cfg.model)
    # Real observations (scans of a layout after a few random steps): random tensors from the
    # specs hit denormal floats in fp32 and time 2-3x slower than training data does.
    td = env.reset()
    for _ in range(5):
        td = env.rand_step(td)["next"]
    td = td.select((NAV, "observation"))
    times = []
    for i in range(repeats + 2):  # the first two warm the allocator and oneDNN's kernels
        for p in (*actor.parameters(), *critic.parameters()):
            p.grad = None
        start = time.perf_counter()
        out = actor(td.clone(False))
        value = critic(td.clone(False))
        loss = out.get((NAV, "action")).sum() + value.get((NAV, "state_value")).sum()
        loss.backward()
        if i >= 2:
            times.append(time.perf_counter() - start)
    return sorted(times)[len(times) // 2]


def main() -> None:
    """Measures both precisions, prints a table and writes JSON."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    parser.add_argument("--threads", type=int, default=0, help="torch threads (0: torch's default)")
    parser.add_argument("--repeats", type=int, default=10)
    parser.add_argument("--precisions", nargs="*", default=["fp32", "bf16"])
    parser.add_argument("--overrides", nargs="*", default=[], help="train.yaml overrides (model.*, algo.*)")
    parser.add_argument("--out", default=str(RESULTS))
    args = parser.parse_args()
    if args.threads:
        torch.set_num_threads(args.threads)
    algo = to_train_config(load("train.yaml", args.overrides))
    frames = algo.frames_per_iteration
    minibatches = frames // algo.algo.minibatch_size
    rows = []
    print(f"{'precision':>9} {'ms/minibatch':>12} {'ceiling frames/s':>16}")
    for precision in args.precisions:
        seconds = towers_step_seconds(precision, algo.algo.minibatch_size, args.repeats, args.overrides)
        ceiling = frames / (algo.algo.epochs * minibatches * seconds)
        rows.append(
            {"precision": precision, "seconds_per_minibatch": seconds, "ceiling_frames_per_s": ceiling}
        )
        print(f"{precision:>9} {seconds * 1e3:>12.1f} {ceiling:>16,.0f}")
    meta = {
        "torch": torch.__version__,
        "threads": torch.get_num_threads(),
        "machine": platform.machine(),
        "frames_per_iteration": frames,
        "minibatch_size": algo.algo.minibatch_size,
        "epochs": algo.algo.epochs,
    }
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"meta": meta, "results": rows}, indent=2))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
