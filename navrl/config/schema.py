"""Typed config schemas: one dataclass per Hydra group, validated before anything is allocated.

Values live in ``conf/<group>/<name>.yaml``; these dataclasses fix the keys, the types and the
defaults (the paper's and the authors' constants), and :func:`validate` names any bad key with its
allowed range. Nothing here imports the rest of navrl.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass, field, fields, is_dataclass
from typing import Any, TypeVar

T = TypeVar("T")

PARADIGMS = ("chasing", "blocking", "crossing")
LAYOUTS = ("adversarial", "swap6", "circle", "random")
# Ring crossings (scenario.ring_share): each start moves by up to this share of half the even
# angular spacing, so neighbours keep at least 1 - RING_JITTER of it.
RING_JITTER = 0.5


class ConfigError(ValueError):
    """An invalid config value: the message names the key, the value and what is allowed."""


def _marker(check: Callable) -> str:
    return f"_navrl_passed_{check.__name__}"


def validated_once(check: Callable[..., T]) -> Callable[..., T]:
    """Runs a whole-config validator once per config object: the object is marked when it passes
    and later calls return it at once. A changed copy (``dataclasses.replace``) carries no mark
    and is checked again; change validated configs through copies, not in place."""

    @functools.wraps(check)
    def run(cfg, *args, **kwargs):
        if getattr(cfg, _marker(run), False):
            return cfg
        check(cfg, *args, **kwargs)
        mark_validated(cfg, run)
        return cfg

    return run


def is_validated(cfg: Any, check: Callable) -> bool:
    """Whether ``cfg`` passed ``check`` (a :func:`validated_once` validator)."""
    return getattr(cfg, _marker(check), False)


def mark_validated(cfg: Any, check: Callable) -> Any:
    """Marks ``cfg`` as passed by ``check`` (for a config derived from a validated one unchanged)."""
    object.__setattr__(cfg, _marker(check), True)
    return cfg


@dataclass
class BoxObstacle:
    """A static rectangular obstacle: centre (m), half extents (m), rotation (rad)."""

    x: float = 0.0
    y: float = 0.0
    half_x: float = 0.5
    half_y: float = 0.5
    angle: float = 0.0


@dataclass
class ArenaConfig:
    """A walled square centred at the origin, optionally with static boxes."""

    size: float = 20.0
    obstacles: list[BoxObstacle] = field(default_factory=list)


@dataclass
class LimitsConfig:
    """Command limits and footprints (m, m/s, rad/s); adversary v_max comes from tau."""

    navigator_half_size: float = 0.1
    navigator_v_min: float = 0.0
    navigator_v_max: float = 1.0
    navigator_omega_max: float = 1.0
    adversary_omega_max: float = 1.0


@dataclass
class LidarConfig:
    """2D LIDAR: beams evenly spaced counter-clockwise from straight ahead, frames stacked.

    ``noise_std`` and ``dropout`` corrupt each fresh navigator scan (sensor noise, not geometry: a
    policy trained without them still reads the same layout): every beam gets N(0, noise_std^2)
    range noise (m), and independently with probability ``dropout`` reads "no return", which is
    ``max_range`` (what navrl/deploy/preprocess.py maps a real LaserScan's inf/NaN/0 to).
    ``cull``: cast each beam only against the boxes within range and angle of it (the same readings
    as testing every beam against every box, at a cost that grows with what can be hit).
    ``cull_compiled_min_pairs``: inside a compiled step (``env.compile``) the culled test runs eagerly
    (data-dependent shapes) while the dense one compiles, so the step culls only from this many
    (sensor, box) pairs per scan (batch x K x boxes each sensor sees). Measured on 2 cores (1024 envs,
    compiled): mixed game (3 072 pairs) 12.7 ms a step dense vs 18.9 culled; swap6 at 256 envs (7 680)
    10.6 vs 14.0; circle at 256 (14 336) 19.1 vs 21.9; swap6 at 1024 (30 720) 35.9 vs 29.4. Session 38
    (ragged lanes, compiled walls and pair geometry; Zen 5, compiled, dense vs culled): swap6 at 64
    envs (1 920 pairs) 2.98 vs 4.46 ms, at 128 (3 840) 3.46 vs 2.73, at 256 (7 680) 7.80 vs 4.90, at
    512 (15 360) 12.4 vs 8.45; the mixed game at 1024 (3 072) 8.49 vs 8.86 (level): the default moved
    from 20 480 to 3 584, between the two.
    ``cull_eager_min_pairs``: the same for eager scans (resets, uncompiled envs), where the cull's
    fixed cost of a few dozen small ops wins from a few hundred pairs (one scan, eager: mixed 64 rows
    (192 pairs) 2.02 ms culled vs 1.16 dense, 256 rows (768) 2.57 vs 3.53; swap6 4 rows (120) 1.24 vs
    0.91, 16 rows (480) 1.49 vs 1.82, 256 rows (7 680) 5.59 vs 52.3).
    ``cull_compiled_rays``: the cull's walls, pair geometry and slab tests run as ``torch.compile``
    kernels (compiled once per process, a few seconds; the same readings; eager where no toolchain is
    found): swap6, 1024 envs, one thread, 2.8 vs 12.5 ms of a 29.6 ms scan. The thresholds above up to
    session 38's were measured without it, session 38's with it.
    ``cull_compiled_rays_min_pairs``: compiled kernels only in scans of at least this many (sensor,
    box) pairs: the compilation (~3 s a process) pays back only over thousands of scans at 2 048 pairs
    (the mixed game at 1024 envs, 3 072 pairs, eager step: 24.0 vs 26.3 ms), so small batches (tests,
    short scripts) never compile.
    """

    n_beams: int = 360
    max_range: float = 3.5
    n_frames: int = 3
    noise_std: float = 0.0
    dropout: float = 0.0
    cull: bool = True
    cull_compiled_min_pairs: int = 3584
    cull_eager_min_pairs: int = 384
    cull_compiled_rays: bool = True
    cull_compiled_rays_min_pairs: int = 2048


# LidarConfig fields that model the sensor's imperfections, not the layout a policy reads.
LIDAR_NOISE_KEYS = ("noise_std", "dropout")
# LidarConfig fields that choose between ray casters with bit-identical readings
# (tests/sim/test_lidar_cull.py): neither what a policy reads nor what a result depends on.
LIDAR_RESULT_NEUTRAL_KEYS = (
    "cull",
    "cull_compiled_min_pairs",
    "cull_eager_min_pairs",
    "cull_compiled_rays",
    "cull_compiled_rays_min_pairs",
)
# EnvConfig fields that are process settings (navrl/runtime.py): they change speed, not readings.
ENV_RESULT_NEUTRAL_KEYS = ("tune_allocator",)


@dataclass
class AggressivenessConfig:
    """Endpoints [at tau=0, at tau=1] of the linear maps tau -> (v_max, side, rho^2)."""

    max_speed: list[float] = field(default_factory=lambda: [0.0, 1.5])
    side: list[float] = field(default_factory=lambda: [0.1, 0.4])
    rho2: list[float] = field(default_factory=lambda: [0.2, 1000.0])


@dataclass
class RewardConfig:
    """Reward weights of the paper (Sec. III-B/C)."""

    progress_weight: float = 2.5
    goal_reward: float = 15.0
    goal_radius: float = 0.5
    collision_reward: float = -15.0
    angular_threshold: float = 1.05
    angular_weight: float = -0.1
    adversary_closing_weight: float = 2.5
    adversary_hit_reward: float = 15.0
    blocking_progress_weight: float = 2.5
    # Reward per second a navigator is under way, <= 0 (not in the paper, whose timeout costs nothing):
    # makes waiting out a crowd until the time limit cost what the evaluation counts it as, a failure.
    time_weight: float = 0.0


ADVERSARY_CRASH_RULES = ("remove", "end_row")
# Hand-written adversary strategies (navrl/game/scripted.py); a row's ("state", "opponent") code is
# 0 for the learned adversaries and 1 + the strategy's index here for a scripted one.
SCRIPTED_STRATEGIES = (
    "pursuit", "lead", "blocker", "still", "walker", "ambush", "cutoff", "zigzag", "team", "shadow", "pincer",
    "procedural", "orbit", "mirror",
)  # fmt: skip
# Strategies that no shipped recipe trains against (sessions 39-40): the held-out suite
# (conf/suite/heldout.yaml) measures how far robustness carries to strategies never met.
# ``orbit`` and ``mirror`` (session 41) were written before any policy trained on ``procedural``, the
# continuous family that spans most of the first six; ``procedural`` itself stays held out because
# training on it did not help (session 42, docs/results.md): it is the suite's randomised set.
HELD_OUT_STRATEGIES = (
    "ambush", "cutoff", "zigzag", "team", "shadow", "pincer", "orbit", "mirror", "procedural",
)  # fmt: skip
# What training rows draw from by default (``still``, people standing in the way, and ``walker``,
# traffic that ignores the robot, are opt-in so that experiment=robust reproduces navrl_robust).
DEFAULT_TRAINING_STRATEGIES = ("pursuit", "lead", "blocker")
# Rows driven by a pooled past snapshot of the learned adversaries (env.opponents.pool_fraction)
# carry the code POOL_CODE_BASE + slot, after the scripted ones.
POOL_CODE_BASE = 1 + len(SCRIPTED_STRATEGIES)
MAX_POOL_SLOTS = 64


# What drives a training row's adversaries, by ("state", "opponent") code: 0 learned, then the
# scripted strategies, then every pool slot as one kind.
OPPONENT_KINDS = ("learned", *SCRIPTED_STRATEGIES, "pool")


# The kind the replay of teacher.steps gives the navigator's self-play samples (scene rows have no
# opponent): apart from every opponent code, so balance_kinds counts them as a kind of their own.
SCENE_KIND_CODE = -1


def opponent_kind_code(kind: str) -> int:
    """The ``("state", "opponent")`` code of an opponent kind, pooled slots clamped to one code
    (compare with ``code.clamp_max(POOL_CODE_BASE)``)."""
    return OPPONENT_KINDS.index(kind)


def opponent_kinds_drawn(cfg: OpponentConfig) -> list[str]:
    """The opponent kinds that training rows under ``cfg`` can draw."""
    kinds = ["learned"] if cfg.scripted_fraction + cfg.pool_fraction < 1 else []
    kinds += list(cfg.strategies) if cfg.scripted_fraction > 0 else []
    return kinds + (["pool"] if cfg.pool_fraction > 0 else [])


def opponent_codes(cfg: OpponentConfig) -> int:
    """How many ``("state", "opponent")`` codes rows under ``cfg`` can carry (learned, scripted, and
    the pool's slots when ``pool_fraction`` > 0)."""
    return POOL_CODE_BASE + (cfg.pool_slots if cfg.pool_fraction > 0 else 0)


@dataclass
class ProceduralConfig:
    """The ``procedural`` strategy's family: each adversary of each row draws its own constants
    uniformly from these ranges (``[low, high]``; low == high fixes one), so one strategy name
    spans pursuit, interception, cut-offs, moving goalkeepers, flankers and ambushes."""

    lead_time: list[float] = field(default_factory=lambda: [0.0, 2.5])  # s it aims ahead of the robot
    # 0: aims along the robot's velocity; 1: along its straight line to the goal at top speed
    goal_weight: list[float] = field(default_factory=lambda: [0.0, 1.0])
    ahead: list[float] = field(default_factory=lambda: [-0.5, 1.5])  # m further along the goal line
    flank: list[float] = field(default_factory=lambda: [-1.5, 1.5])  # m sideways of the goal line
    charge_radius: list[float] = field(default_factory=lambda: [0.3, 1.5])  # m: closer, it charges
    wait_share: float = 0.25  # adversaries that stand still, facing the robot, until it comes near
    wait_radius: list[float] = field(default_factory=lambda: [1.5, 3.0])  # m: how near


@dataclass
class OpponentConfig:
    """Who drives the adversaries of a training row, and the scripted strategies' constants.

    At each reset a row's adversaries become scripted with probability ``scripted_fraction`` (one
    of ``strategies``, uniformly); the others stay learned. With probability ``tau_rehearsal`` a
    row's tau is drawn uniformly from [0, tau] instead of taking the curriculum's tau (rehearsal of
    weaker adversaries once the schedule has moved on). Both 0: no draws, rollouts as before.
    """

    scripted_fraction: float = 0.0
    strategies: list[str] = field(default_factory=lambda: list(DEFAULT_TRAINING_STRATEGIES))
    tau_rehearsal: float = 0.0
    # Rows driven by one of ``pool_slots`` past snapshots of the learned adversaries (the trainer
    # refreshes a slot every ``pool.every`` iterations); drawn after the scripted rows.
    pool_fraction: float = 0.0
    pool_slots: int = 4
    # Training rows: scripted speed = v_max(tau) * speed_scale, drawn per row (evaluation: 1).
    speed_scale: list[float] = field(default_factory=lambda: [0.6, 1.0])
    lead_horizon: float = 3.0  # s, how far ahead interception looks
    guard_distance: list[float] = field(default_factory=lambda: [0.8, 2.0])  # m from the goal
    guard_spacing: float = 0.6  # m between neighbouring blockers' posts
    charge_radius: float = 1.0  # m: a blocker charges a protagonist this close
    arrive_gain: float = 1.5  # 1/s: a blocker slows to gain * distance near its post
    post_tolerance: float = 0.15  # m: a blocker this close to its post turns to face the protagonist
    ambush_radius: float = 2.0  # m: an ambusher waits (facing the protagonist) until it is this close
    zigzag_angle: float = 0.8  # rad: a zigzag pursuer's largest heading offset from the protagonist
    zigzag_wavelength: float = 1.5  # m of closing distance per full left-right-left swing
    shadow_distance: float = 1.0  # m: a shadow keeps this far ahead of the protagonist, on its goal line
    pincer_radius: float = 1.2  # m: pincers take flank slots on a ring this wide, then charge
    orbit_radius: float = 0.5  # m: orbiters circle the protagonist this far out
    orbit_sweep: float = 0.7  # rad: how far round the ring an orbiter aims ahead of its bearing
    procedural: ProceduralConfig = field(default_factory=ProceduralConfig)


@dataclass
class EnvConfig:
    """The world and game constants shared by every scenario."""

    dt: float = 0.1
    max_steps: int = 200
    arena: ArenaConfig = field(default_factory=ArenaConfig)
    limits: LimitsConfig = field(default_factory=LimitsConfig)
    lidar: LidarConfig = field(default_factory=LidarConfig)
    aggressiveness: AggressivenessConfig = field(default_factory=AggressivenessConfig)
    rewards: RewardConfig = field(default_factory=RewardConfig)
    # What an adversary that touches another adversary, a wall or an obstacle does:
    # "remove" (the authors' code: that adversary's episode ends, it leaves the world and the robot
    # goes on) or "end_row" (the paper read literally: the whole episode ends, no outcome).
    adversary_crash: str = "remove"
    # Raise on NaN actions (one host sync per step; switch off for maximum GPU throughput).
    check_actions: bool = True
    # torch.compile the step (physics + LIDAR + rewards): faster at every batch size measured in
    # benchmarks/sim_throughput.py (about 4x at 1024 envs); the first step pays the compile time.
    compile: bool = True
    # Keep glibc malloc from unmapping and re-faulting step-sized buffers (navrl/runtime.py): the
    # mixed game at 1024 envs steps in 9-10 ms instead of 12-14. A process setting, applied when an
    # env is built; changes no result.
    tune_allocator: bool = True
    # Each adversary observes the navigators (protagonist first) plus its nearest
    # `adversary_neighbors` other adversaries (null: all M-1 of them, in agent order). Lets a policy
    # trained with M adversaries (M-1 neighbours) drive crowds of any size.
    adversary_neighbors: int | None = None
    opponents: OpponentConfig = field(default_factory=OpponentConfig)


@dataclass
class ScenarioConfig:
    """Where agents start and who they are.

    ``layout=adversarial``: 1 protagonist + ``n_adversaries``; rows cycle through ``paradigms``.
    ``swap6``/``circle``/``random``: ``n_navigators`` LIDAR robots and no adversaries.
    """

    name: str = "mixed"
    layout: str = "adversarial"
    paradigms: list[str] = field(default_factory=lambda: list(PARADIGMS))
    n_navigators: int = 1
    n_adversaries: int = 3
    tau: float = 0.0
    # Training goals lie this far from the protagonist's start (m), as in the authors' code.
    goal_distance: list[float] = field(default_factory=lambda: [4.0, 5.5])
    # Chasing: adversaries evenly spread on a ring this far around the protagonist (m).
    chase_radius: list[float] = field(default_factory=lambda: [1.0, 2.0])
    # Blocking: adversaries this far from the goal (m), within block_spread (rad) of the
    # goal->start direction, i.e. between the protagonist and its goal region.
    block_radius: list[float] = field(default_factory=lambda: [1.0, 2.0])
    block_spread: float = 1.5708
    # Crossing: adversaries on a line across the path at this fraction of the start->goal
    # distance, spread +-cross_spread (m) sideways, so the goal lies behind them.
    cross_fraction: float = 0.75
    cross_spread: float = 3.0
    circle_radius: float = 4.0
    # Random layout: this share of the rows (drawn at each reset) is a ring crossing instead (the
    # circle layout with radius U[ring_radius] m, centre, rotation and spacing drawn per row).
    ring_share: float = 0.0
    ring_radius: list[float] = field(default_factory=lambda: [2.5, 4.0])
    # Minimum clearance between footprints at the start and between goals (m).
    min_spacing: float = 0.3
    # Keep starts and goals this far inside the walls (m).
    wall_margin: float = 1.0


@dataclass
class GameConfig:
    """Everything ``navrl.make_env`` needs: env constants, scenario, batch, device, seed."""

    env: EnvConfig = field(default_factory=EnvConfig)
    scenario: ScenarioConfig = field(default_factory=ScenarioConfig)
    num_envs: int = 64
    device: str = "cpu"
    seed: int = 0


def steps_in(seconds: float, dt: float) -> int:
    """A time limit (s) in env steps of ``dt`` s: at least 1, a whole step counted once."""
    return max(1, math.ceil(seconds / dt - 1e-9))


def is_int(value: Any) -> bool:
    """True for an int that is not a bool (YAML's true/false must not pass as 1/0)."""
    return isinstance(value, int) and not isinstance(value, bool)


def is_number(value: Any) -> bool:
    """True for an int or float that is neither a bool nor NaN (inf passes: range checks decide)."""
    return isinstance(value, int | float) and not isinstance(value, bool) and not math.isnan(value)


def fail(key: str, value: Any, allowed: str) -> None:
    """Raises the ConfigError every schema uses: key, value and what is allowed."""
    raise ConfigError(f"invalid config value {key}={value!r}: allowed {allowed}")


def _check_range(key: str, value: float, low: float, high: float = math.inf, *, low_open=False):
    ok_low = value > low if low_open else value >= low
    if not (ok_low and value <= high and math.isfinite(value)):
        bracket = "(" if low_open else "["
        fail(key, value, f"{bracket}{low}, {high}]")


def _check_pair(key: str, pair: list[float], low: float, high: float = math.inf) -> None:
    if len(pair) != 2:
        fail(key, pair, "a list [low, high] of two numbers")
    for i, v in enumerate(pair):
        _check_range(f"{key}[{i}]", v, low, high)
    if pair[0] > pair[1]:
        fail(key, pair, "low <= high")


def validate_env(cfg: EnvConfig, prefix: str = "env") -> None:
    """Checks every EnvConfig value; raises ConfigError naming the key and allowed range."""
    _check_range(f"{prefix}.dt", cfg.dt, 0.0, 10.0, low_open=True)
    if cfg.max_steps < 1:
        fail(f"{prefix}.max_steps", cfg.max_steps, "an integer >= 1")
    if cfg.adversary_crash not in ADVERSARY_CRASH_RULES:
        fail(f"{prefix}.adversary_crash", cfg.adversary_crash, f"one of {list(ADVERSARY_CRASH_RULES)}")
    _check_range(f"{prefix}.arena.size", cfg.arena.size, 0.0, low_open=True)
    for i, box in enumerate(cfg.arena.obstacles):
        key = f"{prefix}.arena.obstacles[{i}]"
        _check_range(f"{key}.half_x", box.half_x, 0.0, low_open=True)
        _check_range(f"{key}.half_y", box.half_y, 0.0, low_open=True)
        half = cfg.arena.size / 2
        for name in ("x", "y"):
            _check_range(f"{key}.{name}", getattr(box, name), -half, half)
        _check_range(f"{key}.angle", box.angle, -math.inf, math.inf)  # finite: NaN makes NaN scans
    lim = cfg.limits
    _check_range(f"{prefix}.limits.navigator_half_size", lim.navigator_half_size, 0.0, low_open=True)
    _check_range(f"{prefix}.limits.navigator_v_min", lim.navigator_v_min, 0.0)
    _check_range(f"{prefix}.limits.navigator_v_max", lim.navigator_v_max, lim.navigator_v_min)
    _check_range(f"{prefix}.limits.navigator_omega_max", lim.navigator_omega_max, 0.0)
    _check_range(f"{prefix}.limits.adversary_omega_max", lim.adversary_omega_max, 0.0)
    if cfg.lidar.n_beams < 1:
        fail(f"{prefix}.lidar.n_beams", cfg.lidar.n_beams, "an integer >= 1")
    if cfg.lidar.n_frames < 1:
        fail(f"{prefix}.lidar.n_frames", cfg.lidar.n_frames, "an integer >= 1")
    _check_range(f"{prefix}.lidar.max_range", cfg.lidar.max_range, 0.0, low_open=True)
    _check_range(f"{prefix}.lidar.noise_std", cfg.lidar.noise_std, 0.0)
    _check_range(f"{prefix}.lidar.dropout", cfg.lidar.dropout, 0.0, 1.0)
    for key in ("compile", "check_actions", "tune_allocator"):
        if not isinstance(getattr(cfg, key), bool):
            fail(f"{prefix}.{key}", getattr(cfg, key), "true or false")
    for key in ("cull", "cull_compiled_rays"):
        if not isinstance(getattr(cfg.lidar, key), bool):
            fail(f"{prefix}.lidar.{key}", getattr(cfg.lidar, key), "true or false")
    for key in ("cull_compiled_min_pairs", "cull_eager_min_pairs", "cull_compiled_rays_min_pairs"):
        value = getattr(cfg.lidar, key)
        if not is_int(value) or value < 0:
            fail(f"{prefix}.lidar.{key}", value, "an integer >= 0")
    if cfg.adversary_neighbors is not None and cfg.adversary_neighbors < 0:
        fail(f"{prefix}.adversary_neighbors", cfg.adversary_neighbors, "null or an integer >= 0")
    agg = cfg.aggressiveness
    _check_pair(f"{prefix}.aggressiveness.max_speed", agg.max_speed, 0.0)
    _check_pair(f"{prefix}.aggressiveness.side", agg.side, 0.0)
    if agg.side[0] <= 0:
        fail(f"{prefix}.aggressiveness.side[0]", agg.side[0], "(0, inf]")
    _check_pair(f"{prefix}.aggressiveness.rho2", agg.rho2, 0.0)
    if agg.rho2[0] <= 0:
        fail(f"{prefix}.aggressiveness.rho2[0]", agg.rho2[0], "(0, inf]")
    _check_range(f"{prefix}.rewards.goal_radius", cfg.rewards.goal_radius, 0.0, low_open=True)
    validate_opponents(cfg.opponents, f"{prefix}.opponents")
    _check_range(f"{prefix}.rewards.angular_threshold", cfg.rewards.angular_threshold, 0.0)
    _check_range(f"{prefix}.rewards.time_weight", cfg.rewards.time_weight, -math.inf, 0.0)


def validate_opponents(cfg: OpponentConfig, prefix: str = "env.opponents") -> None:
    """Checks an OpponentConfig; raises ConfigError naming the key and allowed range."""
    _check_range(f"{prefix}.scripted_fraction", cfg.scripted_fraction, 0.0, 1.0)
    _check_range(f"{prefix}.tau_rehearsal", cfg.tau_rehearsal, 0.0, 1.0)
    _check_range(f"{prefix}.pool_fraction", cfg.pool_fraction, 0.0, 1.0 - cfg.scripted_fraction)
    slots = cfg.pool_slots
    if not is_int(slots) or not 1 <= slots <= MAX_POOL_SLOTS:
        fail(f"{prefix}.pool_slots", cfg.pool_slots, f"an integer in [1, {MAX_POOL_SLOTS}]")
    if not cfg.strategies:
        fail(f"{prefix}.strategies", cfg.strategies, f"a non-empty subset of {list(SCRIPTED_STRATEGIES)}")
    for i, name in enumerate(cfg.strategies):
        if name not in SCRIPTED_STRATEGIES:
            fail(f"{prefix}.strategies[{i}]", name, f"one of {list(SCRIPTED_STRATEGIES)}")
    _check_pair(f"{prefix}.speed_scale", cfg.speed_scale, 0.0, 1.0)
    _check_range(f"{prefix}.lead_horizon", cfg.lead_horizon, 0.0)
    _check_pair(f"{prefix}.guard_distance", cfg.guard_distance, 0.0)
    _check_range(f"{prefix}.guard_spacing", cfg.guard_spacing, 0.0)
    _check_range(f"{prefix}.charge_radius", cfg.charge_radius, 0.0)
    _check_range(f"{prefix}.arrive_gain", cfg.arrive_gain, 0.0, low_open=True)
    _check_range(f"{prefix}.post_tolerance", cfg.post_tolerance, 0.0)
    _check_range(f"{prefix}.ambush_radius", cfg.ambush_radius, 0.0)
    _check_range(f"{prefix}.zigzag_angle", cfg.zigzag_angle, 0.0, math.pi / 2)
    _check_range(f"{prefix}.zigzag_wavelength", cfg.zigzag_wavelength, 0.0, low_open=True)
    _check_range(f"{prefix}.shadow_distance", cfg.shadow_distance, 0.0)
    _check_range(f"{prefix}.pincer_radius", cfg.pincer_radius, 0.0, low_open=True)
    _check_range(f"{prefix}.orbit_radius", cfg.orbit_radius, 0.0, low_open=True)
    _check_range(f"{prefix}.orbit_sweep", cfg.orbit_sweep, 0.0, math.pi / 2, low_open=True)
    pc, key = cfg.procedural, f"{prefix}.procedural"
    _check_pair(f"{key}.lead_time", pc.lead_time, 0.0)
    _check_pair(f"{key}.goal_weight", pc.goal_weight, 0.0, 1.0)
    _check_pair(f"{key}.ahead", pc.ahead, -math.inf)
    _check_pair(f"{key}.flank", pc.flank, -math.inf)
    _check_pair(f"{key}.charge_radius", pc.charge_radius, 0.0)
    _check_range(f"{key}.wait_share", pc.wait_share, 0.0, 1.0)
    _check_pair(f"{key}.wait_radius", pc.wait_radius, 0.0)


def max_agents(cfg: ScenarioConfig, env: EnvConfig) -> int:
    """How many of the scenario's smallest footprints, each with ``min_spacing`` around it, tile
    the arena: no layout can place more agents (a bound checked before any buffer is allocated)."""
    side = 2 * env.limits.navigator_half_size
    if cfg.layout == "adversarial" and env.aggressiveness.side:
        side = min(side, env.aggressiveness.side[0])
    spacing = cfg.min_spacing if math.isfinite(cfg.min_spacing) and cfg.min_spacing > 0 else 0.0
    count = (env.arena.size / (side + spacing)) ** 2 if side + spacing > 0 else math.inf
    return int(count) if math.isfinite(count) and count < 2**62 else 2**62


def validate_counts(cfg: ScenarioConfig, env: EnvConfig, prefix: str = "scenario") -> None:
    """Checks n_navigators and n_adversaries are integers in [0, max_agents] (see :func:`max_agents`)."""
    limit = max_agents(cfg, env)
    for name in ("n_navigators", "n_adversaries"):
        value = getattr(cfg, name)
        if not is_int(value) or not 0 <= value <= limit:
            fail(f"{prefix}.{name}", value, f"an integer in [0, {limit}] (footprints that fit the arena)")
    if cfg.n_navigators + cfg.n_adversaries > limit:
        fail(f"{prefix}.n_adversaries", cfg.n_adversaries, f"n_navigators + n_adversaries <= {limit}")


def validate_scenario(cfg: ScenarioConfig, env: EnvConfig, prefix: str = "scenario") -> None:
    """Checks a ScenarioConfig against the env it will run in."""
    if cfg.layout not in LAYOUTS:
        fail(f"{prefix}.layout", cfg.layout, f"one of {list(LAYOUTS)}")
    _check_range(f"{prefix}.min_spacing", cfg.min_spacing, 0.0)
    validate_counts(cfg, env, prefix)
    _check_range(f"{prefix}.tau", cfg.tau, 0.0, 1.0)
    half = env.arena.size / 2
    _check_range(f"{prefix}.wall_margin", cfg.wall_margin, 0.0, half, low_open=True)
    _check_range(f"{prefix}.min_spacing", cfg.min_spacing, 0.0)
    _check_range(f"{prefix}.ring_share", cfg.ring_share, 0.0, 1.0)
    if cfg.ring_share > 0 and cfg.layout != "random":
        fail(f"{prefix}.ring_share", cfg.ring_share, f"0 unless {prefix}.layout is random")
    if cfg.layout == "adversarial":
        if not cfg.paradigms:
            fail(f"{prefix}.paradigms", cfg.paradigms, f"a non-empty subset of {list(PARADIGMS)}")
        for i, p in enumerate(cfg.paradigms):
            if p not in PARADIGMS:
                fail(f"{prefix}.paradigms[{i}]", p, f"one of {list(PARADIGMS)}")
        if cfg.n_navigators != 1:
            fail(f"{prefix}.n_navigators", cfg.n_navigators, "1 in the adversarial layout")
        if cfg.n_adversaries < 1:
            fail(f"{prefix}.n_adversaries", cfg.n_adversaries, "an integer >= 1 (adversarial)")
        room = env.arena.size - 2 * cfg.wall_margin
        _check_pair(f"{prefix}.goal_distance", cfg.goal_distance, 0.0, room)
        if cfg.goal_distance[0] <= 0:
            fail(f"{prefix}.goal_distance[0]", cfg.goal_distance[0], f"(0, {room}]")
        _check_pair(f"{prefix}.chase_radius", cfg.chase_radius, 0.0, room)
        _check_pair(f"{prefix}.block_radius", cfg.block_radius, 0.0, room)
        _check_range(f"{prefix}.block_spread", cfg.block_spread, 0.0, math.pi)
        _check_range(f"{prefix}.cross_fraction", cfg.cross_fraction, 0.0, 1.0)
        _check_range(f"{prefix}.cross_spread", cfg.cross_spread, 0.0, room)
    else:
        if cfg.n_adversaries != 0:
            fail(f"{prefix}.n_adversaries", cfg.n_adversaries, f"0 in the {cfg.layout} layout")
        if cfg.layout == "swap6" and cfg.n_navigators != 6:
            fail(f"{prefix}.n_navigators", cfg.n_navigators, "6 in the swap6 layout")
        if cfg.n_navigators < 1:
            fail(f"{prefix}.n_navigators", cfg.n_navigators, "an integer >= 1")
        if cfg.layout == "circle":
            _check_range(
                f"{prefix}.circle_radius",
                cfg.circle_radius,
                0.0,
                half - cfg.wall_margin,
                low_open=True,
            )
        if cfg.layout == "random" and cfg.ring_share > 0:
            _check_pair(f"{prefix}.ring_radius", cfg.ring_radius, 0.0, half - cfg.wall_margin)
            # Neighbours' closest chord on the smallest ring must clear two footprints' circles.
            gap = 2 * math.pi / cfg.n_navigators * (1 - RING_JITTER) if cfg.n_navigators > 1 else math.pi
            need = (2 * math.sqrt(2) * env.limits.navigator_half_size + cfg.min_spacing) / (
                2 * math.sin(gap / 2)
            )
            if cfg.ring_radius[0] < need:
                fail(
                    f"{prefix}.ring_radius[0]",
                    cfg.ring_radius[0],
                    f"[{need:.2f}, {half - cfg.wall_margin}] m for {cfg.n_navigators} robots",
                )
        if cfg.layout == "swap6" and half - cfg.wall_margin < 8.0:
            fail("env.arena.size", env.arena.size, ">= 16 + 2*scenario.wall_margin for swap6")


@validated_once
def validate(cfg: GameConfig) -> GameConfig:
    """Validates a whole GameConfig (raises ConfigError); returns it for chaining."""
    validate_env(cfg.env)
    validate_scenario(cfg.scenario, cfg.env)
    if cfg.num_envs < 1:
        fail("num_envs", cfg.num_envs, "an integer >= 1")
    if not (cfg.device == "cpu" or cfg.device.startswith(("cuda", "mps"))):
        fail("device", cfg.device, "'cpu', 'cuda', 'cuda:N' or 'mps'")
    return cfg


def leaf_paths(node: Any, prefix: str = "") -> list[str]:
    """Dotted paths of every leaf field of a dataclass instance or type."""
    out: list[str] = []
    for f in fields(node):
        path = f"{prefix}{f.name}"
        value = getattr(node, f.name) if not isinstance(node, type) else None
        if value is not None and is_dataclass(value):
            out.extend(leaf_paths(value, path + "."))
        else:
            out.append(path)
    return out
