"""Typed schemas of the training groups: schedule, algo, collector, logger, and the whole run."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import torch

from navrl.config.model_schema import ModelConfig, validate_model
from navrl.config.schema import (
    OPPONENT_KINDS,
    SCRIPTED_STRATEGIES,
    ConfigError,
    EnvConfig,
    GameConfig,
    ScenarioConfig,
    fail,
    is_int,
    is_number,
    is_validated,
    mark_validated,
    opponent_kinds_drawn,
    validate,
    validate_scenario,
    validated_once,
)

SCHEDULE_UNITS = ("iterations", "frames")
LOGGERS = ("csv", "wandb", "tensorboard", "none")
COLLECTOR_KINDS = ("local", "distributed")  # local: in-process / multiprocess; distributed: torch.distributed
LAUNCHERS = ("mp", "submitit")  # how distributed workers start: local processes, or SLURM jobs
DIST_BACKENDS = ("gloo", "nccl", "mpi")
DEVICE_FORMS = "'cpu', 'auto' (cuda when available), 'cuda', 'cuda:N' or 'mps'"


def resolve_device(device: str) -> str:
    """The concrete torch device name of a config device: ``"auto"`` -> ``"cuda"`` or ``"cpu"``."""
    if device == "auto":
        return "cuda" if torch.cuda.is_available() else "cpu"
    return device


def _valid_device_name(device: str) -> bool:
    if device in ("cpu", "auto", "cuda", "mps"):
        return True
    head, _, index = device.partition(":")
    return head == "cuda" and index.isdigit()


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
    # Adaptive path-following: the schedule's clock advances only while the protagonist's training
    # success rate (an exponential moving average, weight ``smoothing`` on the past) is at least
    # this, so tau waits where the protagonist falls behind. 0: the clock always runs (fixed schedule).
    min_success: float = 0.0
    smoothing: float = 0.9
    # The share of each step the adaptive clock still adds while the protagonist is behind (a
    # deadline: tau reaches 1 by horizon / min_pace at the latest). 0: it waits as long as it takes.
    min_pace: float = 0.0
    # What the clock reads: "level" (success >= min_success) or "progress" (it runs once the
    # fast average, `smoothing`, is within max_progress of a slow one, `slow_smoothing`: success
    # has stopped rising or falling at the current tau; min_success is then a floor, 0: none).
    gate: str = "level"
    slow_smoothing: float = 0.98
    max_progress: float = 0.05


NAVIGATOR_ADVANTAGE_GROUPS = ("batch", "opponent")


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
    # How the navigator's advantages are standardised (with normalize_advantage): "batch", over all
    # its valid samples; "opponent", separately in each (opponent kind, paradigm) cell of the game
    # rows (learned, each scripted strategy, pooled), so rows it cannot win do not set the scale
    # for rows it could (per-task normalisation, as in multi-task RL). Adversaries: per paradigm.
    navigator_advantage_groups: str = "batch"
    train_adversaries: bool = True
    # Adversaries on a slower timescale: their Adam steps use lr x this (1: the navigator's lr).
    adversary_lr_scale: float = 1.0
    # Fraction of the run's iterations after which the adversaries stop learning (they keep
    # playing, frozen): the protagonist's last phase then meets a fixed opponent. 1: never.
    adversary_train_until: float = 1.0
    # A minibatch step whose loss or gradient is NaN/inf is skipped (and logged); this many
    # skipped in a row stop the run, the last checkpoint (always finite) left as it was.
    max_nonfinite_updates: int = 10


@dataclass
class SlurmWorkerConfig:
    """SLURM resources of each distributed worker job (``collector.launcher=submitit``)."""

    partition: str = "cpu"
    timeout_min: int = 60
    cpus_per_task: int = 8
    gpus_per_node: int = 0
    mem_gb: int = 16


@dataclass
class CollectorConfig:
    """Workers and envs. ``kind=local``: 1 worker collects in the training process, more run as
    local processes; ``kind=distributed``: workers join a torch.distributed group (``launcher`` mp
    on this machine, submitit on SLURM) and the trainer is rank 0."""

    kind: str = "local"
    workers: int = 1
    envs_per_worker: int = 64
    device: str = "cpu"  # where envs step and the collection policy runs
    launcher: str = "mp"
    backend: str = "gloo"  # torch.distributed backend (gloo on CPU)
    tcp_port: int = 10003  # rank 0's port; the control store uses the next free one above
    slurm: SlurmWorkerConfig = field(default_factory=SlurmWorkerConfig)


@dataclass
class LoggerConfig:
    """torchrl logger backend and naming."""

    backend: str = "csv"
    project: str = "navrl"
    log_every: int = 1


VALIDATION_SCENES = ("swap6", "circle", "random")  # multi-robot layouts a validation slice can hold
SCENE_SEED_OFFSET = 500_000  # the scene rows' envs are seeded apart from the game workers


@dataclass
class ValidationConfig:
    """Checkpoint selection: every ``every`` iterations once the curriculum's tau >= ``start_tau``,
    score the navigator on a held-out slice (navrl/training/validation.py) and keep the best."""

    every: int = 0  # iterations between validations; 0: no validation, no best.pt
    start_tau: float = 1.0  # only iterations whose tau reaches this are validated
    # Adversary drivers, each in every paradigm of the scenario: scripted strategies
    # (SCRIPTED_STRATEGIES) or "learned" (the run's own adversaries, a moving target).
    opponents: list[str] = field(default_factory=lambda: ["pursuit", "lead", "blocker", "still"])
    max_speed: float | None = 1.0  # m/s of the validation adversaries at tau = 1 (null: v_max(1))
    episodes: int = 48  # per opponent and paradigm
    scenes: list[str] = field(default_factory=lambda: ["circle"])  # multi-robot layouts, no adversaries
    scene_navigators: int = 8  # robots per circle/random scene (swap6 has 6)
    scene_episodes: int = 32
    scene_jitter: float = 0.1  # m, uniform on each scene start (as navrl-eval start_jitter)
    # Selection with a floor on the scenes: an iteration whose every scene validates at >= this
    # success rate outranks any that does not, and the score decides within each group (0: off,
    # the score alone), so that adversarial gains never buy a checkpoint that lost its manners.
    scene_floor: float = 0.0
    # With it, s: an iteration holds the floor only if every scene's extra time (over the robots
    # that arrived) is also at most this, so that a slow but safe snapshot ranks with those that
    # lost their manners (null: off). E.g. ORCA's swap6 extra time + 2 s, the scene target.
    scene_time_ceiling: float | None = None
    # Within a floor group, a later iteration scoring at least the group's best score minus this
    # is kept instead (0: the best score, ties to the later): snapshots 10 iterations apart differ
    # by ~2 points from the slice's noise alone, and the later one has trained longer.
    later_margin: float = 0.0
    time_limit: float = 25.0  # simulated seconds before an adversarial validation episode times out
    scene_time_limit: float = 60.0  # the same for the multi-robot scenes (as navrl-eval's time_limit)
    seed: int = 31337  # its own episodes: not the suite's, not the final evaluation's


@dataclass
class SceneRowsConfig:
    """Self-play rows for the navigator (the DRLMACA setup beside the game): ``envs`` extra envs of
    a multi-robot ``layout`` in which every one of ``navigators`` robots runs the learned navigator
    and no adversary plays. Their samples join the navigator's PPO loss (weight ``loss_weight``),
    valued by a critic of their own, so the policy is also rewarded for manners among robots that
    avoid it back, which the game alone never asks for. A frozen navigator (best-response runs)
    collects none: nothing there learns from them."""

    envs: int = 0  # 0: off
    layout: str = "random"  # random, circle or swap6 (swap6 holds 6 robots)
    navigators: int = 6
    # Starts and goals this far inside the walls (m): in the 20 m arena, 6 m leaves an 8 m square,
    # where random robots with 4-5.5 m goals meet (the whole arena would leave them apart).
    wall_margin: float = 6.0
    horizon: int = 64  # env steps per scene env per iteration (episodes run on across iterations)
    loss_weight: float = 1.0  # of the scene rows' PPO loss against the game rows'
    # Random layout: this share of the episodes is a ring crossing (scenario.ring_share: starts
    # on a ring of radius U[ring_radius] m, goals antipodal), where every robot meets every other.
    ring_share: float = 0.0
    ring_radius: list[float] = field(default_factory=lambda: [2.5, 4.0])


@dataclass
class PoolConfig:
    """The past snapshots of the learned adversaries that drive ``env.opponents.pool_fraction`` of
    the game's rows (opponent diversity from the learners' own history). Every slot starts as the
    initial adversary; every ``every`` iterations the current adversary replaces the oldest slot.
    Pooled rows teach the learned adversaries nothing (their actions are not the learner's)."""

    every: int = 50  # iterations between snapshots
    # Other runs' adversaries (shipped names or policy .pt files with an adversary actor) that hold
    # the first len(league) of env.opponents.pool_slots for the whole run, never replaced: opponent
    # diversity beyond the run's own history. The other slots rotate snapshots as above.
    league: list[str] = field(default_factory=list)


TEACHER_MODES = ("mix", "imitate")
# The keys of teacher.scene and teacher.scene_ring among TeacherConfig.names() (not opponent kinds).
SCENE_TEACHER = "scene"
SCENE_RING_TEACHER = "scene_ring"
SCENE_TEACHERS = (SCENE_TEACHER, SCENE_RING_TEACHER)


@dataclass
class TeacherConfig:
    """Imitation of teacher controllers on the navigator's own rows (DAgger-style: a teacher labels
    the states the learner visits). Each iteration the teachers, e.g. the privileged ``oracle``
    planner or specialist LIDAR policies, read the collected rows' keys and write the command they
    would have given; the navigator actor's deterministic command (the one navrl-eval runs) is
    pulled towards it by a squared error, added to PPO's loss with a weight that decays linearly
    to 0. The actor still sees only LIDAR, goal and velocity: no teacher is ever deployed.

    ``routes`` distils specialists: the rows whose adversaries are of a listed kind (``learned``,
    a scripted strategy, ``pool``) are labelled by that kind's teacher; the other rows by
    ``controller``, or not at all when it is null."""

    # A navrl-eval controller name (oracle, oracle_lidar_range, cadrl, orca, ...), a shipped policy
    # or a path/to/policy.pt (its deterministic command); null: off (for the rows no route takes).
    controller: str | None = None
    # Opponent kind -> teacher (the same names as ``controller``; null: no route), e.g.
    # {pursuit: specialist.pt}.
    routes: dict[str, str | None] = field(default_factory=lambda: dict.fromkeys(OPPONENT_KINDS))
    # Of the imitation loss (mean squared command error, each command dim scaled by its range)
    # at iteration 0, against PPO's loss of weight 1.
    weight: float = 1.0
    # Fraction of the iterations over which the weight decays to 0 (1: to the last iteration).
    until: float = 0.5
    # "mix": imitation is added to PPO's loss; "imitate": the navigator actor learns from its
    # teachers only (PPO's clipped objective and entropy bonus dropped for it, its critic still
    # learns): DAgger on the learner's own rows, e.g. to merge specialists into one policy.
    mode: str = "mix"
    # Aggregated DAgger: > 0 keeps the labelled samples of the last ``replay`` iterations and, after
    # each PPO update, takes ``steps`` imitation-only minibatches (algo.minibatch_size) from them,
    # instead of an imitation term in PPO's minibatches. 0: off.
    steps: int = 0
    replay: int = 20
    # With steps > 0: each replay minibatch draws every opponent kind present equally often (the
    # scene rows' samples count as one more kind).
    balance_kinds: bool = False
    # With balance_kinds: the fraction of each replay minibatch drawn from the scene rows' samples
    # (the other kinds split the rest equally), e.g. to weigh the multi-robot manners more than
    # one kind in 1 + the opponent kinds; null: an equal share like every kind.
    scene_share: float | None = None
    # The teacher of the navigator's self-play rows (scene_rows): a baseline (orca, cadrl, ...:
    # built for those rows' env), a shipped policy or a path/to/policy.pt, e.g. the policy a run
    # starts from, so that distilling adversary specialists does not cost the multi-robot
    # manners; null: those rows carry no labels.
    scene: str | None = None
    # The teacher of the self-play rows that are ring crossings (scene_rows.ring_share), in place of
    # ``scene`` there: e.g. an assertive ``scene`` for the random layouts (swap6's time) and a
    # courteous one where all robots meet at once (circle's success). null: ``scene`` labels them.
    scene_ring: str | None = None
    # A safety filter over the adversarial rows' teachers (``controller`` and ``routes``, not the
    # self-play ones): a planner with a ``guide`` option (lidar_planner) that keeps each teacher's
    # command unless it scores ``guide_slack`` worse than the planner's best, e.g. specialists'
    # labels with the planner's goal-aware dodges where they are predicted to collide; null: off.
    filter: str | None = None
    # That planner's options (its conf/controller keys, e.g. {guide_slack: 20.0}); not ``guide``.
    filter_options: dict[str, Any] = field(default_factory=dict)

    def names(self) -> dict[str, str]:
        """Every teacher by what it labels: ``"*"`` for ``controller`` (all unrouted rows),
        ``"scene"`` / ``"scene_ring"`` for ``scene`` / ``scene_ring`` (the self-play rows, the ring
        crossings among them), else the opponent kind of ``routes``."""
        routed = {kind: name for kind, name in self.routes.items() if name is not None}
        scene = {SCENE_TEACHER: self.scene} if self.scene is not None else {}
        if self.scene_ring is not None:
            scene[SCENE_RING_TEACHER] = self.scene_ring
        return ({"*": self.controller} if self.controller is not None else {}) | routed | scene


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
    validation: ValidationConfig = field(default_factory=ValidationConfig)
    scene_rows: SceneRowsConfig = field(default_factory=SceneRowsConfig)
    pool: PoolConfig = field(default_factory=PoolConfig)
    teacher: TeacherConfig = field(default_factory=TeacherConfig)
    name: str = "default"
    seed: int = 0
    iterations: int = 100
    checkpoint_every: int = 10
    eval_episodes: int = 200
    resume: str | None = None
    # A shipped policy name or a policy.pt whose actors start this run (fine-tuning): the navigator
    # actor, and the adversary actor where the file has one; critics, optimisers, tau and counters
    # start fresh. With ``resume`` the checkpoint wins and this is not read.
    init_from: str | None = None
    # Which of init_from's actors are loaded ("navigator", "adversary"): [adversary] starts a fresh
    # (e.g. wider) navigator against the file's trained adversaries.
    init_actors: list[str] = field(default_factory=lambda: ["navigator", "adversary"])
    threads: int = 0  # torch intra-op threads in the trainer; 0 keeps torch's default
    train_device: str = "cpu"  # where models, GAE and losses run ("auto": cuda when available)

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
        """The GameConfig of one worker's env (already validated when this config is)."""
        game = GameConfig(
            env=self.env,
            scenario=self.scenario,
            num_envs=self.collector.envs_per_worker,
            device=resolve_device(self.collector.device),
            seed=self.seed,
        )
        return mark_validated(game, validate) if is_validated(self, validate_train) else game

    def scene_game(self) -> GameConfig | None:
        """The GameConfig of the navigator's self-play rows (``scene_rows``); None when off."""
        r = self.scene_rows
        if r.envs == 0:
            return None
        scenario = ScenarioConfig(
            name=r.layout,
            layout=r.layout,
            n_navigators=r.navigators,
            n_adversaries=0,
            wall_margin=r.wall_margin,
            ring_share=r.ring_share,
            ring_radius=list(r.ring_radius),
        )
        game = GameConfig(
            env=self.env,
            scenario=scenario,
            num_envs=r.envs,
            device=resolve_device(self.collector.device),
            seed=self.seed + SCENE_SEED_OFFSET,
        )
        return mark_validated(game, validate) if is_validated(self, validate_train) else game


def validate_devices(cfg: TrainConfig) -> None:
    """Checks ``collector.device`` and ``train_device`` (name form, and CUDA present where it must be)."""
    for key, value in (("collector.device", cfg.collector.device), ("train_device", cfg.train_device)):
        if not isinstance(value, str) or not _valid_device_name(value):
            fail(key, value, DEVICE_FORMS)
    # Remote (SLURM) workers may have GPUs the trainer lacks: only local devices are checked.
    local = [("train_device", cfg.train_device)]
    if not (cfg.collector.kind == "distributed" and cfg.collector.launcher == "submitit"):
        local.append(("collector.device", cfg.collector.device))
    for key, value in local:
        if value.startswith("cuda"):
            if not torch.cuda.is_available():
                fail(key, value, f"{DEVICE_FORMS}; CUDA is not available on this machine (use cpu or auto)")
            index = int(value.partition(":")[2] or 0)
            if index >= torch.cuda.device_count():
                fail(key, value, f"a device index < {torch.cuda.device_count()} (visible CUDA devices)")


def validate_collector(cfg: TrainConfig) -> None:
    """Checks the collector group: kinds, launcher, backend, port and worker resources."""
    c = cfg.collector
    if c.kind not in COLLECTOR_KINDS:
        fail("collector.kind", c.kind, f"one of {list(COLLECTOR_KINDS)}")
    if c.workers < 1:
        fail("collector.workers", c.workers, "an integer >= 1")
    if c.envs_per_worker < 1:
        fail("collector.envs_per_worker", c.envs_per_worker, "an integer >= 1")
    if c.launcher not in LAUNCHERS:
        fail("collector.launcher", c.launcher, f"one of {list(LAUNCHERS)}")
    if c.backend not in DIST_BACKENDS:
        fail("collector.backend", c.backend, f"one of {list(DIST_BACKENDS)}")
    if c.kind == "distributed" and c.backend == "nccl":
        # Batches travel as CPU tensors to the trainer; NCCL only moves CUDA tensors.
        fail(
            "collector.backend", c.backend, "gloo or mpi for distributed collection (nccl needs CUDA tensors)"
        )
    if c.kind == "distributed" and c.device != "cpu":
        fail(
            "collector.device",
            c.device,
            "'cpu' with collector.kind=distributed (gloo moves CPU tensors only; train_device may be cuda)",
        )
    if not 1024 <= c.tcp_port <= 65534:
        fail("collector.tcp_port", c.tcp_port, "an integer in [1024, 65534] (the store takes port + 1)")
    sl = c.slurm
    for key, value, low in (
        ("timeout_min", sl.timeout_min, 1),
        ("cpus_per_task", sl.cpus_per_task, 1),
        ("gpus_per_node", sl.gpus_per_node, 0),
        ("mem_gb", sl.mem_gb, 1),
    ):
        if value < low:
            fail(f"collector.slurm.{key}", value, f"an integer >= {low}")
    if not sl.partition:
        fail("collector.slurm.partition", sl.partition, "a non-empty SLURM partition name")


@validated_once
def validate_train(cfg: TrainConfig) -> TrainConfig:
    """Validates every group of a TrainConfig (raises ConfigError naming the key)."""
    validate_devices(cfg)
    validate_collector(cfg)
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
    if not 0 <= s.min_success <= 1:
        fail("schedule.min_success", s.min_success, "[0, 1] (0: a fixed schedule)")
    if not 0 <= s.smoothing < 1:
        fail("schedule.smoothing", s.smoothing, "[0, 1)")
    if not 0 <= s.min_pace <= 1:
        fail("schedule.min_pace", s.min_pace, "[0, 1] (0: the adaptive clock waits as long as it takes)")
    from navrl.curriculum import CLOCK_GATES

    if s.gate not in CLOCK_GATES:
        fail("schedule.gate", s.gate, f"one of {list(CLOCK_GATES)}")
    if s.gate == "progress" and not s.smoothing < s.slow_smoothing < 1:
        allowed = f"({s.smoothing}, 1) (slower than schedule.smoothing)"
        fail("schedule.slow_smoothing", s.slow_smoothing, allowed)
    if not 0 <= s.max_progress <= 1:
        fail("schedule.max_progress", s.max_progress, "[0, 1]")
    a = cfg.algo
    for key, value, low in (
        ("horizon", a.horizon, 1),
        ("minibatch_size", a.minibatch_size, 1),
        ("epochs", a.epochs, 1),
        ("max_nonfinite_updates", a.max_nonfinite_updates, 1),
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
    if a.navigator_advantage_groups not in NAVIGATOR_ADVANTAGE_GROUPS:
        allowed = f"one of {list(NAVIGATOR_ADVANTAGE_GROUPS)}"
        fail("algo.navigator_advantage_groups", a.navigator_advantage_groups, allowed)
    if not (math.isfinite(a.adversary_lr_scale) and a.adversary_lr_scale > 0):
        fail("algo.adversary_lr_scale", a.adversary_lr_scale, "(0, inf)")
    if not 0 < a.adversary_train_until <= 1:
        fail("algo.adversary_train_until", a.adversary_train_until, "(0, 1] (a fraction of the iterations)")
    if a.minibatch_size > cfg.frames_per_iteration:
        fail(
            "algo.minibatch_size",
            a.minibatch_size,
            f"<= frames per iteration ({cfg.frames_per_iteration} = workers x envs x horizon)",
        )
    if cfg.logger.backend not in LOGGERS:
        fail("logger.backend", cfg.logger.backend, f"one of {list(LOGGERS)}")
    if cfg.iterations < 1:
        fail("iterations", cfg.iterations, "an integer >= 1")
    if cfg.checkpoint_every < 1:
        fail("checkpoint_every", cfg.checkpoint_every, "an integer >= 1")
    if cfg.threads < 0:
        fail("threads", cfg.threads, "an integer >= 0")
    if cfg.init_from is not None and (not isinstance(cfg.init_from, str) or not cfg.init_from.strip()):
        fail("init_from", cfg.init_from, "a shipped policy name or a policy .pt path, or null")
    actors = list(cfg.init_actors) if isinstance(cfg.init_actors, (list, tuple)) else None
    if not actors or len(set(actors)) != len(actors) or not set(actors) <= {"navigator", "adversary"}:
        fail("init_actors", cfg.init_actors, "a non-empty list of distinct names from [navigator, adversary]")
    validate_validation(cfg.validation)
    validate_scene_rows(cfg)
    validate_pool(cfg)
    validate_teacher(cfg)
    return cfg


def validate_teacher(cfg: TrainConfig) -> None:
    """Checks ``teacher.*`` (the controllers' names are checked where they are built, by
    navrl-train); each route's kind must be one the training rows draw."""
    t = cfg.teacher
    if not (math.isfinite(t.weight) and t.weight >= 0):
        fail("teacher.weight", t.weight, "[0, inf) (0: off)")
    if not 0 < t.until <= 1:
        fail("teacher.until", t.until, "(0, 1] (a fraction of the iterations)")
    if t.mode not in TEACHER_MODES:
        fail("teacher.mode", t.mode, f"one of {list(TEACHER_MODES)}")
    if t.mode == "imitate" and not t.names():
        fail("teacher.mode", t.mode, "mix unless teacher.controller or a teacher.routes entry is set")
    if not is_int(t.steps) or t.steps < 0:
        fail("teacher.steps", t.steps, "an integer >= 0 (imitation minibatches per iteration; 0: off)")
    if not is_int(t.replay) or t.replay < 1:
        fail("teacher.replay", t.replay, "an integer >= 1 (iterations of labelled samples kept)")
    if not isinstance(t.balance_kinds, bool):
        fail("teacher.balance_kinds", t.balance_kinds, "true or false")
    if t.scene_share is not None:
        if not is_number(t.scene_share):
            fail("teacher.scene_share", t.scene_share, "a fraction in (0, 1) or null")
        if not 0 < t.scene_share < 1:
            fail("teacher.scene_share", t.scene_share, "(0, 1) (of each replay minibatch) or null")
        if not (t.balance_kinds and t.steps > 0 and t.scene is not None):
            fail(
                "teacher.scene_share",
                t.scene_share,
                "null unless teacher.balance_kinds, teacher.steps > 0 and teacher.scene are set",
            )
    if t.steps > 0 and not t.names():
        fail("teacher.steps", t.steps, "0 unless teacher.controller or a teacher.routes entry is set")
    if t.mode == "imitate" and t.weight <= 0:
        fail("teacher.weight", t.weight, "(0, inf) with teacher.mode=imitate (the actor's only loss)")
    if t.controller is not None and (not isinstance(t.controller, str) or not t.controller.strip()):
        fail("teacher.controller", t.controller, "a controller name (oracle, cadrl, ...), a policy or null")
    drawn = opponent_kinds_drawn(cfg.env.opponents)
    for kind, name in t.routes.items():
        if kind not in OPPONENT_KINDS:
            fail("teacher.routes", kind, f"opponent kinds among {list(OPPONENT_KINDS)}")
        if name is None:
            continue
        if kind not in drawn:
            fail(f"teacher.routes.{kind}", name, f"null: routes for the kinds the rows draw ({drawn})")
        if not isinstance(name, str) or not name.strip():
            fail(f"teacher.routes.{kind}", name, "a controller name, a shipped policy or a policy .pt")
    if t.scene is not None:
        if not isinstance(t.scene, str) or not t.scene.strip():
            allowed = "a baseline (orca, ...), a shipped policy, a path/to/policy.pt or null"
            fail("teacher.scene", t.scene, allowed)
        if cfg.scene_rows.envs == 0:
            fail("teacher.scene", t.scene, "null unless scene_rows.envs > 0 (it labels those rows)")
        if cfg.model.privileged_actor:
            fail("teacher.scene", t.scene, "null with model.privileged_actor (it reads whole game rows)")
    if t.scene_ring is not None:
        if not isinstance(t.scene_ring, str) or not t.scene_ring.strip():
            allowed = "a baseline (orca, ...), a shipped policy, a path/to/policy.pt or null"
            fail("teacher.scene_ring", t.scene_ring, allowed)
        if t.scene is None or cfg.scene_rows.ring_share == 0:
            need = "null unless teacher.scene and scene_rows.ring_share > 0"
            fail("teacher.scene_ring", t.scene_ring, need)
    if t.filter is not None:
        if not isinstance(t.filter, str) or not t.filter.strip():
            fail("teacher.filter", t.filter, "a planner with a guide option (lidar_planner) or null")
        if t.controller is None and not any(t.routes.values()):
            fail("teacher.filter", t.filter, "null unless teacher.controller or teacher.routes are set")
    if "guide" in t.filter_options:
        fail("teacher.filter_options.guide", t.filter_options["guide"], "unset (each route's teacher guides)")
    if t.filter_options and t.filter is None:
        fail("teacher.filter_options", dict(t.filter_options), "empty unless teacher.filter is set")
    if not t.names():
        return
    key = "teacher.controller" if t.controller is not None else "teacher.routes"
    if not (cfg.scenario.layout == "adversarial" and cfg.scenario.n_adversaries > 0):
        fail(
            key,
            t.controller if t.controller is not None else {k: v for k, v in t.routes.items() if v},
            "null unless the scenario has adversaries (the teachers command the game's protagonist)",
        )


def validate_pool(cfg: TrainConfig) -> None:
    """Checks ``pool.every``, ``pool.league`` and that pooled rows have learned adversaries to
    snapshot."""
    if not is_int(cfg.pool.every) or cfg.pool.every < 1:
        fail("pool.every", cfg.pool.every, "an integer >= 1 (iterations between snapshots)")
    fraction = cfg.env.opponents.pool_fraction
    league = cfg.pool.league
    if any(not isinstance(entry, str) or not entry.strip() for entry in league):
        fail("pool.league", league, "shipped policy names or policy .pt paths (no blank entries)")
    if league and fraction <= 0:
        fail("pool.league", league, "[] unless env.opponents.pool_fraction > 0 (no row would meet them)")
    if len(league) > cfg.env.opponents.pool_slots:
        fail(
            "pool.league",
            f"{len(league)} entries",
            f"at most env.opponents.pool_slots={cfg.env.opponents.pool_slots} (each holds one slot)",
        )
    adversarial = cfg.scenario.layout == "adversarial" and cfg.scenario.n_adversaries > 0
    if fraction > 0 and not (adversarial and cfg.algo.train_adversaries):
        fail(
            "env.opponents.pool_fraction",
            fraction,
            "0 unless the scenario has adversaries and algo.train_adversaries=true (nothing to snapshot)",
        )


def validate_scene_rows(cfg: TrainConfig) -> None:
    """Checks ``scene_rows.*`` and that the scene fits the arena (raises ConfigError naming the key)."""
    r = cfg.scene_rows
    if r.envs < 0:
        fail("scene_rows.envs", r.envs, "an integer >= 0 (0: off)")
    if r.envs == 0:
        return
    if r.layout not in VALIDATION_SCENES:
        fail("scene_rows.layout", r.layout, f"one of {list(VALIDATION_SCENES)}")
    if r.navigators < 2 or (r.layout == "swap6" and r.navigators != 6):
        allowed = "6 for swap6" if r.layout == "swap6" else "an integer >= 2"
        fail("scene_rows.navigators", r.navigators, allowed)
    if not (math.isfinite(r.wall_margin) and 0 <= r.wall_margin < cfg.env.arena.size / 2):
        fail("scene_rows.wall_margin", r.wall_margin, f"[0, {cfg.env.arena.size / 2}) m (half the arena)")
    if r.horizon < 1:
        fail("scene_rows.horizon", r.horizon, "an integer >= 1")
    if not (math.isfinite(r.loss_weight) and r.loss_weight > 0):
        fail("scene_rows.loss_weight", r.loss_weight, "(0, inf)")
    game = cfg.scene_game()
    if r.ring_share != 0:
        validate_scenario(game.scenario, game.env, "scene_rows")  # ring keys named scene_rows.*
    try:
        validate(game)
    except ConfigError as err:
        fail("scene_rows.navigators", r.navigators, f"a {r.layout} scene the arena holds ({err})")


def validate_validation(v: ValidationConfig, prefix: str = "validation") -> None:
    """Checks ``validation.*``: counts, tau, opponents and scenes (raises ConfigError naming the key)."""
    if v.every < 0:
        fail(f"{prefix}.every", v.every, "an integer >= 0 (0: off)")
    if not 0 <= v.start_tau <= 1:
        fail(f"{prefix}.start_tau", v.start_tau, "[0, 1]")
    allowed = [*SCRIPTED_STRATEGIES, "learned"]
    for i, name in enumerate(v.opponents):
        if name not in allowed:
            fail(f"{prefix}.opponents[{i}]", name, f"one of {allowed}")
    for i, name in enumerate(v.scenes):
        if name not in VALIDATION_SCENES:
            fail(f"{prefix}.scenes[{i}]", name, f"one of {list(VALIDATION_SCENES)}")
    if v.every and not (v.opponents or v.scenes):
        fail(f"{prefix}.opponents", v.opponents, "at least one opponent or scene when validation.every > 0")
    if v.max_speed is not None and not (math.isfinite(v.max_speed) and v.max_speed > 0):
        fail(f"{prefix}.max_speed", v.max_speed, "null or (0, inf) m/s")
    for key, value, low in (
        ("episodes", v.episodes, 1),
        ("scene_episodes", v.scene_episodes, 1),
        ("scene_navigators", v.scene_navigators, 2),
    ):
        if value < low:
            fail(f"{prefix}.{key}", value, f"an integer >= {low}")
    if not 0 <= v.scene_floor <= 1:
        fail(f"{prefix}.scene_floor", v.scene_floor, "[0, 1] (a success rate; 0: off)")
    c = v.scene_time_ceiling
    if c is not None and not (is_number(c) and 0 < c < math.inf):
        fail(f"{prefix}.scene_time_ceiling", c, "null or (0, inf) s (of each scene's extra time)")
    if not 0 <= v.later_margin < 1:
        fail(f"{prefix}.later_margin", v.later_margin, "[0, 1) (of the validation score; 0: off)")
    if not (math.isfinite(v.scene_jitter) and v.scene_jitter >= 0):
        fail(f"{prefix}.scene_jitter", v.scene_jitter, "[0, inf) m")
    for key in ("time_limit", "scene_time_limit"):
        value = getattr(v, key)
        if not (math.isfinite(value) and value > 0):
            fail(f"{prefix}.{key}", value, "(0, inf) s")
