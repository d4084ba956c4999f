"""torchrl loggers by name: csv (default), wandb (offline without an account), tensorboard."""

from __future__ import annotations

import os
from pathlib import Path

from torchrl.record.loggers import CSVLogger, Logger

from navrl.config.train_schema import LoggerConfig


def make_logger(cfg: LoggerConfig, run_dir: Path, experiment: str, config=None) -> Logger | None:
    """A torchrl Logger writing under ``run_dir`` (None for backend 'none')."""
    if cfg.backend == "none":
        return None
    if cfg.backend == "csv":
        return CSVLogger(exp_name=experiment, log_dir=str(run_dir / "logs"))
    if cfg.backend == "tensorboard":
        try:
            import tensorboard  # noqa: F401
        except ImportError as err:
            raise RuntimeError(
                "logger=tensorboard needs the tensorboard package: pip install 'navrl[tensorboard]'"
            ) from err
        from torchrl.record.loggers import TensorboardLogger

        return TensorboardLogger(exp_name=experiment, log_dir=str(run_dir / "logs"))
    from torchrl.record.loggers import WandbLogger

    # Never prompt or hang: without an API key, log offline into the run dir.
    mode = os.environ.get("WANDB_MODE") or ("online" if os.environ.get("WANDB_API_KEY") else "offline")
    logger = WandbLogger(
        exp_name=experiment, project=cfg.project, save_dir=str(run_dir), offline=mode != "online"
    )
    if config is not None:
        logger.log_hparams(config)
    return logger
