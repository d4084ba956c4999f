"""Training: collectors, per-group PPO, the curriculum's tau, checkpoints and loggers."""

from navrl.training.loop import Trainer

__all__ = ["Trainer"]
