"""Typed config of the policy and value networks (paper Fig. 2 and the authors' ``model/net.py``).

Defaults are the authors' constants. Shapes that the env decides (beams, frames, number of agents,
action dims, LIDAR range) are not here: the builders in :mod:`navrl.models` read them from the specs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from navrl.config.schema import fail, is_int

ADVERSARY_NETWORKS = ("mlp", "conv")
PRECISIONS = ("fp32", "bf16", "auto")


@dataclass
class ModelConfig:
    """Network sizes: the navigator's conv LIDAR trunk and the adversaries' MLP (or conv) trunk."""

    # Navigator trunk: Conv1d(F->C, k1, s1, p1) -> ReLU -> Conv1d(C->C, k2, s2, p2) -> ReLU
    # -> flatten -> Linear(-> lidar_fc) -> ReLU -> cat(goal_polar, velocity) -> Linear(-> hidden) -> ReLU.
    conv_channels: int = 32
    conv1_kernel: int = 5
    conv1_stride: int = 2
    conv1_padding: int = 1
    conv2_kernel: int = 3
    conv2_stride: int = 2
    conv2_padding: int = 1
    lidar_fc: int = 256
    hidden: int = 128
    # State-independent log standard deviation at initialisation (pre-tanh Gaussian), both groups.
    init_log_std: float = 0.0
    # Adversary trunk: "mlp" (the authors' code) or "conv" (the paper's "same architecture as Fig. 2").
    adversary_network: str = "mlp"
    adversary_hidden: int = 128
    # Hidden Linear+ReLU layers of the adversary trunk (the authors' code has 1).
    adversary_layers: int = 2
    # Arithmetic of the navigator's LIDAR trunk: "fp32", or "bf16" autocast (the trunk's convs and
    # linears only; heads, log-probs and losses stay fp32). bf16 is 2-3x faster on CPUs with
    # AVX512-BF16/AMX (benchmarks/train_throughput.py); slow where the CPU lacks it. "auto": bf16
    # where the device runs it natively, else fp32 (navrl/models/precision.py). navrl-train's
    # model (conf/model/paper.yaml) says auto since session 37 (the learning test and two seeds of
    # a tuned run learn in bf16 as in fp32); the recipes of shipped policies pin fp32; a
    # ModelConfig built in Python stays fp32. Exported files are fp32 whatever the run used.
    precision: str = "fp32"
    # Asymmetric actor-critic (Pinto et al. 2017): the navigator's critic also reads the privileged
    # state (each adversary's position and velocity in the protagonist's frame, tau, paradigm and
    # opponent kind) in adversarial games. The actor, the part that is deployed, is unchanged.
    privileged_critic: bool = False
    # A ceiling row, never a robot: the navigator's actor also reads every other agent's exact
    # position and velocity in its own frame (each agent encoded alike and max-pooled, so any
    # number of agents), beside its LIDAR, goal and velocity. It measures how much of the gap to
    # the privileged planner is perception; export and the robot controller refuse it.
    privileged_actor: bool = False
    # Run the conv trunks' Conv1d layers as unit-height channels-last conv2d on CPU: the same
    # weights and state dict, equal up to float rounding; oneDNN's NHWC kernels run Fig. 2's thin
    # convs faster (trunk fwd + bwd at batch 1024, 2 threads: 99 vs 120 ms; the robust_long
    # recipe's whole PPO update 4.33 vs 4.52 s, interleaved A/B). false: nn.Conv1d.
    conv_channels_last: bool = True


def validate_model(cfg: ModelConfig, prefix: str = "model") -> ModelConfig:
    """Checks every ModelConfig value; raises ConfigError naming the key; returns cfg for chaining."""
    positive = (
        "conv_channels",
        "conv1_kernel",
        "conv1_stride",
        "conv2_kernel",
        "conv2_stride",
        "lidar_fc",
        "hidden",
        "adversary_hidden",
        "adversary_layers",
    )
    for name in positive:
        value = getattr(cfg, name)
        if not is_int(value) or value < 1:
            fail(f"{prefix}.{name}", value, "an integer >= 1")
    for name in ("conv1_padding", "conv2_padding"):
        value = getattr(cfg, name)
        if not is_int(value) or value < 0:
            fail(f"{prefix}.{name}", value, "an integer >= 0")
    log_std = cfg.init_log_std
    if (
        isinstance(log_std, bool)
        or not isinstance(log_std, int | float)
        or not math.isfinite(log_std)
        or not -10.0 <= log_std <= 5.0
    ):
        fail(f"{prefix}.init_log_std", log_std, "a number in [-10.0, 5.0]")
    for name in ("privileged_critic", "privileged_actor", "conv_channels_last"):
        if not isinstance(getattr(cfg, name), bool):
            fail(f"{prefix}.{name}", getattr(cfg, name), "true or false")
    if cfg.precision not in PRECISIONS:
        fail(f"{prefix}.precision", cfg.precision, f"one of {list(PRECISIONS)}")
    if cfg.adversary_network not in ADVERSARY_NETWORKS:
        fail(f"{prefix}.adversary_network", cfg.adversary_network, f"one of {list(ADVERSARY_NETWORKS)}")
    return cfg
