"""Typed schemas of the training groups: schedule, algo, collector, logger, and the whole run."""

from __future__ import annotations

from dataclasses import dataclass, field

from navrl.config.model_schema import ModelConfig, validate_model
from navrl.config.schema import (
    EnvConfig,
    GameConfig,
    ScenarioConfig,
    fail,
    validate,
)

SCHEDULE_UNITS = ("iterations", "frames")
LOGGERS = ("csv", "wandb", "tensorboard", "none")


@dataclass
class ScheduleConfig:
    """tau(progress): see :class:`navrl.curriculum.Schedule`; horizon E in ``unit``."""

    name: str = "discrete"
    horizon: float = 60.0
    unit: str = "iterations"
    temperature: float = 1.0
    center: float | None = None
    value: float = 1.0
    levels: int = 4


@dataclass
class AlgoConfig:
    """PPO constants. Defaults are the authors' (``algo=ppo_paper``)."""

    name: str = "ppo_paper"
    horizon: int = 128  # env steps per env per iteration
    gamma: float = 0.99
    lmbda: float = 0.95
    minibatch_size: int = 1024  # transitions (env rows x steps) per gradient step
    epochs: int = 2
    clip_epsilon: float = 0.1
    lr: float = 5e-5
    entropy_coeff: float = 5e-4
    critic_coeff: float = 20.0
    max_grad_norm: float = 0.5
    normalize_advantage: bool = True
    train_adversaries: bool = True


@dataclass
class CollectorConfig:
    """Workers and envs; 1 worker collects in the training process."""

    workers: int = 1
    envs_per_worker: int = 64
    device: str = "cpu"


@dataclass
class LoggerConfig:
    """torchrl logger backend and naming."""

    backend: str = "csv"
    project: str = "navrl"
    log_every: int = 1


@dataclass
class TrainConfig:
    """A whole training run: game, model, algorithm, curriculum, collection, logging."""

    env: EnvConfig = field(default_factory=EnvConfig)
    scenario: ScenarioConfig = field(default_factory=ScenarioConfig)
    schedule: ScheduleConfig = field(default_factory=ScheduleConfig)
    algo: AlgoConfig = field(default_factory=AlgoConfig)
    model: ModelConfig = field(default_factory=ModelConfig)
    collector: CollectorConfig = field(default_factory=CollectorConfig)
    logger: LoggerConfig = field(default_factory=LoggerConfig)
    name: str = "default"
    seed: int = 0
    iterations: int = 100
    checkpoint_every: int = 10
    eval_episodes: int = 200
    resume: str | None = None
    threads: int = 0  # torch intra-op threads in the trainer; 0 keeps torch's default

    @property
    def frames_per_iteration(self) -> int:
        """Env steps (rows x time) collected per iteration over all workers."""
        return self.collector.workers * self.collector.envs_per_worker * self.algo.horizon

    @property
    def minibatches(self) -> int:
        """Gradient steps per epoch."""
        return max(1, self.frames_per_iteration // self.algo.minibatch_size)

    @property
    def total_frames(self) -> int:
        """Env steps over the whole run."""
        return self.iterations * self.frames_per_iteration

    def game(self) -> GameConfig:
        """The GameConfig of one worker's env."""
        return GameConfig(
            env=self.env,
            scenario=self.scenario,
            num_envs=self.collector.envs_per_worker,
            device=self.collector.device,
            seed=self.seed,
        )


def validate_train(cfg: TrainConfig) -> TrainConfig:
    """Validates every group of a TrainConfig (raises ConfigError naming the key)."""
    validate(cfg.game())
    validate_model(cfg.model)
    from navrl.curriculum import SCHEDULES

    s = cfg.schedule
    if s.name not in SCHEDULES:
        fail("schedule.name", s.name, f"one of {list(SCHEDULES)}")
    if s.unit not in SCHEDULE_UNITS:
        fail("schedule.unit", s.unit, f"one of {list(SCHEDULE_UNITS)}")
    if not s.horizon > 0:
        fail("schedule.horizon", s.horizon, "(0, inf)")
    if not s.temperature > 0:
        fail("schedule.temperature", s.temperature, "(0, inf)")
    if not 0 <= s.value <= 1:
        fail("schedule.value", s.value, "[0, 1]")
    if s.levels < 2:
        fail("schedule.levels", s.levels, "an integer >= 2")
    a = cfg.algo
    for key, value, low in (
        ("horizon", a.horizon, 1),
        ("minibatch_size", a.minibatch_size, 1),
        ("epochs", a.epochs, 1),
    ):
        if value < low:
            fail(f"algo.{key}", value, f"an integer >= {low}")
    for key, value in (("gamma", a.gamma), ("lmbda", a.lmbda)):
        if not 0 <= value <= 1:
            fail(f"algo.{key}", value, "[0, 1]")
    for key, value in (("clip_epsilon", a.clip_epsilon), ("lr", a.lr)):
        if not value > 0:
            fail(f"algo.{key}", value, "(0, inf)")
    for key, value in (
        ("entropy_coeff", a.entropy_coeff),
        ("critic_coeff", a.critic_coeff),
        ("max_grad_norm", a.max_grad_norm),
    ):
        if value < 0:
            fail(f"algo.{key}", value, "[0, inf)")
    if a.minibatch_size > cfg.frames_per_iteration:
        fail(
            "algo.minibatch_size",
            a.minibatch_size,
            f"<= frames per iteration ({cfg.frames_per_iteration} = workers x envs x horizon)",
        )
    c = cfg.collector
    if c.workers < 1:
        fail("collector.workers", c.workers, "an integer >= 1")
    if c.envs_per_worker < 1:
        fail("collector.envs_per_worker", c.envs_per_worker, "an integer >= 1")
    if cfg.logger.backend not in LOGGERS:
        fail("logger.backend", cfg.logger.backend, f"one of {list(LOGGERS)}")
    if cfg.iterations < 1:
        fail("iterations", cfg.iterations, "an integer >= 1")
    if cfg.checkpoint_every < 1:
        fail("checkpoint_every", cfg.checkpoint_every, "an integer >= 1")
    if cfg.threads < 0:
        fail("threads", cfg.threads, "an integer >= 0")
    return cfg
