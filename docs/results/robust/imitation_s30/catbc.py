"""Session 30's experiment, kept as its record (it patches navrl's controller lookup for one
study run; not a supported tool). Question: does behaviour cloning of the clairvoyant planner
fail (session 29: 23.6% suite with a squared error on the Gaussian actor's mean) because a
unimodal regression averages the planner's discrete choices? Here the same 102k labelled states
(session 29's demos.py, every label one of the planner's 5 x 7 command grid) train a classifier
over the grid; the controller drives the grid command of highest probability.

fit:   python catbc.py fit DEMOS.pt[,DEMOS2.pt] OUT_catbc.pt --epochs 15
suite: python catbc.py suite OUT_catbc.pt RUN_DIR   (navrl-study robust on the 36 suite cells)
multi: python catbc.py multi OUT_catbc.pt RUN_DIR   (navrl-eval swap6 + circle)
"""

from __future__ import annotations

import argparse
import time

import torch
from tensordict.nn import TensorDictModuleBase
from torch import nn

from navrl.baselines.oracle import command_grid
from navrl.config.model_schema import ModelConfig
from navrl.config.schema import EnvConfig
from navrl.models.navigator import LidarEncoder
from navrl.training.pretrained import load_policy

NAV = "navigator"
OBS = ("lidar", "goal_polar", "velocity")
N_SPEEDS, N_TURNS = 5, 7  # the clairvoyant's grid (conf/controller/clairvoyant.yaml)


class GridClassifier(nn.Module):
    """(lidar [*B, 3, 360] m, goal_polar [*B, 2], velocity [*B, 2]) -> logits [*B, 35]."""

    def __init__(self) -> None:
        super().__init__()
        env = EnvConfig()
        self.encoder = LidarEncoder(
            env.lidar.n_frames, env.lidar.n_beams, env.lidar.max_range, 4, ModelConfig()
        )
        self.head = nn.Linear(ModelConfig().hidden, N_SPEEDS * N_TURNS)

    def forward(self, lidar, goal_polar, velocity):
        return self.head(self.encoder(lidar, goal_polar, velocity))


class GridController(TensorDictModuleBase):
    """Writes ``("navigator", "action")`` [B, K, 2]: the grid command of highest logit."""

    def __init__(self, net: GridClassifier) -> None:
        super().__init__()
        self.net = net.eval()
        self.register_buffer("grid", command_grid(EnvConfig(), N_SPEEDS, N_TURNS))
        self.in_keys = [(NAV, "observation", k) for k in OBS]
        self.out_keys = [(NAV, "action")]

    @torch.no_grad()
    def forward(self, td):
        logits = self.net(*(td.get(k) for k in self.in_keys))
        td.set((NAV, "action"), self.grid[logits.argmax(-1)])
        return td


def fit(args):
    parts = [torch.load(f, weights_only=True) for f in args.data.split(",")]
    data = {k: torch.cat([p[k] for p in parts]).squeeze(1) for k in parts[0]}
    grid = command_grid(EnvConfig(), N_SPEEDS, N_TURNS)
    dist, label = torch.cdist(data["action"], grid).min(-1)
    assert float(dist.max()) < 1e-4, "a label off the planner's grid"
    n = label.numel()
    print("samples", n, "class counts", torch.bincount(label, minlength=grid.shape[0]).tolist())
    net = GridClassifier()
    # The trunk starts as the shipped LIDAR policy's (the learner the demos were recorded beside).
    actors, _ = load_policy("navrl_robust_long")
    encoder = actors["navigator_actor"].module[0].module.encoder
    net.encoder.load_state_dict(encoder.state_dict())
    g = torch.Generator().manual_seed(0)
    perm = torch.randperm(n, generator=g)
    n_val = n // 10
    val, tr = perm[:n_val], perm[n_val:]
    opt = torch.optim.Adam(net.parameters(), lr=args.lr)

    def loss_acc(idx):
        logits = net(*(data[k][idx] for k in OBS))
        loss = nn.functional.cross_entropy(logits, label[idx])
        return loss, (logits.argmax(-1) == label[idx]).float().mean()

    best = (float("inf"), -1, None)
    for epoch in range(args.epochs):
        net.train()
        t0, tot = time.time(), 0.0
        order = tr[torch.randperm(tr.numel(), generator=g)]
        for i in range(0, order.numel(), args.batch):
            idx = order[i : i + args.batch]
            loss, _ = loss_acc(idx)
            opt.zero_grad()
            loss.backward()
            opt.step()
            tot += float(loss.detach()) * idx.numel()
        net.eval()
        with torch.no_grad():
            vl, va = loss_acc(val)
        print(
            f"epoch {epoch}: train ce {tot / tr.numel():.3f} val ce {float(vl):.3f}"
            f" acc {float(va):.3f} ({time.time() - t0:.0f} s)",
            flush=True,
        )
        if float(vl) < best[0]:
            best = (float(vl), epoch, {k: v.clone() for k, v in net.state_dict().items()})
    print(f"best epoch {best[1]} val ce {best[0]:.3f}")
    torch.save(best[2], args.out)


def _patch(path: str) -> None:
    """Lets navrl-eval's lookup build the grid controller for ``path`` (this run only)."""
    import navrl.evaluation.runner as runner
    import navrl.evaluation.suite as suite

    build, check = runner.build_controller, suite.check_controller

    def build_controller(name, game, options=None, deterministic=True):
        if name != path:
            return build(name, game, options, deterministic)
        net = GridClassifier()
        net.load_state_dict(torch.load(path, weights_only=True))
        return GridController(net)

    def check_controller(name, env):
        return None if name == path else check(name, env)

    runner.build_controller, suite.check_controller = build_controller, check_controller


def evaluate(args, kind):
    from omegaconf import OmegaConf

    from navrl.config import load
    from navrl.config.study_schema import StudyConfig, validate_study

    _patch(args.policy)
    if kind == "suite":
        from navrl.studies.robust import run_robust

        cfg = load(
            "conf/study.yaml",
            [f"controllers=[{args.policy}]", "scenarios=[chasing,blocking,crossing]", "episodes=200"],
        )
        wanted = {k: v for k, v in cfg.items() if k != "hydra"}
        study = validate_study(
            OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(StudyConfig), wanted))
        )
        print(run_robust(study, args.run_dir))
    else:
        from navrl.evaluation.report import markdown_table
        from navrl.evaluation.suite import run_evaluation, to_eval_config

        cfg = to_eval_config(
            load(
                "conf/eval.yaml",
                [
                    f"controllers=[{args.policy}]",
                    "scenarios=[swap6,circle]",
                    "episodes=200",
                    "start_jitter=0.1",
                    "figures=false",
                ],
            )
        )
        print(markdown_table(run_evaluation(cfg, args.run_dir)))


if __name__ == "__main__":
    p = argparse.ArgumentParser()
    sub = p.add_subparsers(dest="cmd", required=True)
    f = sub.add_parser("fit")
    f.add_argument("data")
    f.add_argument("out")
    f.add_argument("--epochs", type=int, default=15)
    f.add_argument("--lr", type=float, default=3e-4)
    f.add_argument("--batch", type=int, default=512)
    for name in ("suite", "multi"):
        e = sub.add_parser(name)
        e.add_argument("policy")
        e.add_argument("run_dir")
    a = p.parse_args()
    torch.set_num_threads(2)
    fit(a) if a.cmd == "fit" else evaluate(a, a.cmd)
