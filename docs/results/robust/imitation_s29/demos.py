"""Session 29's experiment, kept as its record (it reaches into navrl.evaluation.runner's private
helpers; not a supported tool). Feasibility: label states with the clairvoyant planner, clone it
into the LIDAR actor, score it.

collect: python demos.py collect OUT.pt --episodes 64 --seed 1000 --beta 0.5 [--cheap]
  cells = (adversary driver) x (chasing, blocking, crossing), tau 1 with max speed 1.0 (scripted)
  or the learner's own co-trained adversaries (1.5 m/s). Each row is driven by the clairvoyant
  (prob beta) or by the learner policy; every live state is labelled with the clairvoyant command.
clone:   python demos.py clone OUT.pt POLICY_OUT.pt --epochs 20
"""

from __future__ import annotations

import argparse
import time

import torch
from tensordict.nn import TensorDictModuleBase

from navrl.config import load
from navrl.evaluation.runner import _adversary_driver, _navigator_driver, cell_game_config
from navrl.evaluation.scenarios import with_adversaries
from navrl.evaluation.suite import preflight, to_eval_config
from navrl.game import NavigationGame
from navrl.training.checkpoint import load_checkpoint, save_checkpoint
from navrl.training.pretrained import load_policy, pretrained_path

NAV = "navigator"
LEARNER = "navrl_robust_long"
OBS = ("lidar", "velocity", "goal_polar")


class Mixed(TensorDictModuleBase):
    """Labels every live row with the expert; rows with ``drive`` True step the expert's command."""

    def __init__(self, expert, learner, drive):
        super().__init__()
        self.expert, self.learner, self.drive = expert, learner, drive
        self.in_keys, self.out_keys = list(expert.in_keys), [(NAV, "action")]
        self.records = []

    def forward(self, td):
        done = td.get("done", None)
        b = td.batch_size[0]
        live = torch.ones(b, dtype=torch.bool) if done is None else ~done.reshape(b)
        obs = {k: td.get((NAV, "observation", k)).clone() for k in OBS}
        td = self.expert(td)
        label = td.get((NAV, "action")).clone()
        td = self.learner(td)
        mine = td.get((NAV, "action"))
        action = torch.where(self.drive[:, None, None], label, mine)
        td.set((NAV, "action"), action)
        if live.any():
            self.records.append({**{k: v[live] for k, v in obs.items()}, "action": label[live]})
        return td


def collect(args):
    sets = [(LEARNER, None), ("lead", 1.0), ("blocker", 1.0), ("pursuit", 1.0)]
    out = {k: [] for k in (*OBS, "action")}
    opts = []
    if args.cheap:
        opts = [
            "++controller_options.clairvoyant.commit_steps=[8]",
            "++controller_options.clairvoyant.samples=1",
            "++controller_options.clairvoyant.horizon_steps=16",
        ]
    for si, (adv, speed) in enumerate(sets):
        for pi, paradigm in enumerate(("chasing", "blocking", "crossing")):
            if f"{adv}:{paradigm}" in args.skip.split(","):
                continue
            t0 = time.time()
            ov = [
                "controllers=[clairvoyant]",
                f"scenarios=[{paradigm}]",
                f"episodes={args.episodes}",
                f"seed={args.seed + 10 * si + pi}",
                f"adversary_policy={adv}",
                "tau=1.0",
                "figures=false",
                f"time_limit={args.time_limit}",
                *opts,
            ]
            if speed is not None:
                ov.append(f"env.aggressiveness.max_speed=[0.0,{speed}]")
            cfg = to_eval_config(load("conf/eval.yaml", ov))
            (scenario,) = preflight(cfg)
            scenario = with_adversaries(scenario, cfg.n_adversaries)
            game = cell_game_config(scenario, cfg)
            env = NavigationGame(game)
            expert = _navigator_driver(scenario, "clairvoyant", game, cfg)
            adversary = _adversary_driver(scenario, game, cfg)
            expert.bind(game, adversary)
            learner = _navigator_driver(scenario, LEARNER, game, cfg)
            g = torch.Generator().manual_seed(args.seed + si * 3 + pi)
            drive = torch.rand(args.episodes, generator=g) < args.beta
            driver = Mixed(expert, learner, drive)
            with torch.random.fork_rng(devices=[]), torch.no_grad():
                torch.manual_seed(cfg.seed)
                td = env.reset(scenario.reset_td(args.episodes, env.device))
                for _ in range(cfg.max_steps):
                    td = driver(td)
                    td = adversary(td)
                    nxt = env.step(td)["next"]
                    if bool(nxt["done"].all()):
                        td = nxt
                        break
                    td = nxt
            for r in driver.records:
                for k in out:
                    out[k].append(r[k])
            n = sum(r["action"].shape[0] for r in driver.records)
            print(f"{adv}@{speed} {paradigm}: {n} labels, {time.time() - t0:.0f} s", flush=True)
            torch.save({k: torch.cat(v) for k, v in out.items()}, args.out)
    data = {k: torch.cat(v) for k, v in out.items()}
    torch.save(data, args.out)
    print({k: tuple(v.shape) for k, v in data.items()})


def clone(args):
    parts = [torch.load(f, weights_only=True) for f in args.data.split(",")]
    data = {k: torch.cat([p[k] for p in parts]) for k in parts[0]}
    print("samples", data["action"].shape[0])
    actors, cfg = load_policy(LEARNER)
    actor = actors["navigator_actor"]
    actor.train()
    lim = cfg.env.limits
    low = torch.tensor([lim.navigator_v_min, -lim.navigator_omega_max])
    high = torch.tensor([lim.navigator_v_max, lim.navigator_omega_max])
    span = high - low
    n = data["action"].shape[0]
    g = torch.Generator().manual_seed(0)
    perm = torch.randperm(n, generator=g)
    n_val = max(n // 10, 1)
    val, tr = perm[:n_val], perm[n_val:]
    opt = torch.optim.Adam(actor.parameters(), lr=args.lr)
    from tensordict import TensorDict

    def batch(idx):
        td = TensorDict({(NAV, "observation", k): data[k][idx] for k in OBS}, batch_size=[idx.numel()])
        return td

    def loss_of(idx):
        td = batch(idx)
        dist = actor.get_dist(td)
        pred = dist.deterministic_sample
        return (((pred - data["action"][idx]) / span) ** 2).mean()

    with torch.no_grad():
        print(f"before: val mse {float(loss_of(val)):.4f}")
    best = (float("inf"), -1, None)
    for epoch in range(args.epochs):
        order = tr[torch.randperm(tr.numel(), generator=g)]
        tot = 0.0
        for i in range(0, order.numel(), args.batch):
            idx = order[i : i + args.batch]
            loss = loss_of(idx)
            opt.zero_grad()
            loss.backward()
            opt.step()
            tot += float(loss.detach()) * idx.numel()
        with torch.no_grad():
            v = float(loss_of(val))
            print(f"epoch {epoch}: train {tot / tr.numel():.4f} val {v:.4f}", flush=True)
        if v < best[0]:
            best = (v, epoch, {k: t.clone() for k, t in actor.state_dict().items()})
    print(f"best epoch {best[1]} val {best[0]:.4f}")
    actor.load_state_dict(best[2])
    payload = load_checkpoint(pretrained_path(LEARNER))
    payload["modules"]["navigator_actor"] = actor.state_dict()
    save_checkpoint(args.out, payload)
    print("wrote", args.out)


if __name__ == "__main__":
    p = argparse.ArgumentParser()
    sub = p.add_subparsers(dest="cmd", required=True)
    c = sub.add_parser("collect")
    c.add_argument("out")
    c.add_argument("--episodes", type=int, default=64)
    c.add_argument("--seed", type=int, default=1000)
    c.add_argument("--beta", type=float, default=0.5)
    c.add_argument("--cheap", action="store_true")
    c.add_argument("--skip", default="")
    c.add_argument("--time-limit", type=float, default=30.0)
    k = sub.add_parser("clone")
    k.add_argument("data")
    k.add_argument("out")
    k.add_argument("--epochs", type=int, default=20)
    k.add_argument("--lr", type=float, default=3e-4)
    k.add_argument("--batch", type=int, default=512)
    a = p.parse_args()
    torch.set_num_threads(2)
    collect(a) if a.cmd == "collect" else clone(a)
