"""``navrl-demo``: the Markov game end to end on this machine, with a readable summary.

Runs a straight-to-goal protagonist against random adversaries in every paradigm at tau=0 and
tau=1 (one batched env per tau) and prints success / collision / timeout rates and env-steps/s.
"""

from __future__ import annotations

import argparse
import time

import torch
from tqdm import tqdm

import navrl
from navrl.baselines import straight_to_goal_command
from navrl.config import PARADIGMS


def run(num_envs: int, steps: int, tau: float, seed: int, progress: tqdm) -> dict:
    """Rolls one batched env for ``steps`` steps; returns outcome counts per paradigm."""
    env = navrl.make_env("mixed", num_envs=num_envs, seed=seed, tau=tau)
    torch.manual_seed(seed)
    td = env.reset()
    counts = torch.zeros(len(PARADIGMS), 4)  # episodes, success, collision, timeout
    start = time.perf_counter()
    for _ in range(steps):
        td["navigator", "action"] = straight_to_goal_command(td["navigator", "observation", "goal_polar"])
        td["adversary", "action"] = env.full_action_spec["adversary", "action"].rand()
        stepped, td = env.step_and_maybe_reset(td)
        nxt = stepped["next"]
        done = nxt["done"].squeeze(-1)
        para = nxt["state", "paradigm"].squeeze(-1)
        arrived = nxt["navigator", "info", "arrived"].squeeze(-1).any(-1)
        collided = nxt["navigator", "info", "collided"].squeeze(-1).any(-1)
        outcome = torch.stack(
            (done, done & arrived & ~collided, done & collided, nxt["truncated"].squeeze(-1)), -1
        ).float()
        counts.index_add_(0, para, outcome)
        progress.update(1)
    elapsed = time.perf_counter() - start
    return {"counts": counts, "steps_per_s": num_envs * steps / elapsed}


def main(argv: list[str] | None = None) -> None:
    """Entry point of ``navrl-demo``."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--num-envs", type=int, default=256)
    parser.add_argument("--steps", type=int, default=400)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    taus = (0.0, 1.0)
    results = {}
    with tqdm(total=len(taus) * args.steps, desc="simulating", unit="step") as bar:
        for tau in taus:
            results[tau] = run(args.num_envs, args.steps, tau, args.seed, bar)
    print("\nStraight-to-goal protagonist vs random adversaries (no learning yet)")
    print(f"{'tau':>4} {'paradigm':<9} {'episodes':>8} {'success':>8} {'collision':>9} {'timeout':>8}")
    for tau, res in results.items():
        for i, name in enumerate(PARADIGMS):
            ep, ok, col, to = res["counts"][i].tolist()
            ep = max(ep, 1)
            print(f"{tau:>4.1f} {name:<9} {int(ep):>8} {ok / ep:>8.1%} {col / ep:>9.1%} {to / ep:>8.1%}")
    for tau, res in results.items():
        print(f"tau={tau}: {res['steps_per_s']:,.0f} env-steps/s ({args.num_envs} envs, eager)")


if __name__ == "__main__":
    main()
