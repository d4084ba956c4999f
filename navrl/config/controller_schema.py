"""Typed options of the baseline controllers (``conf/controller/<name>.yaml``).

Command limits (v_max, omega_max) and dt are not here: the controllers read them from the env's
:class:`~navrl.config.schema.EnvConfig`. Nothing here imports the rest of navrl.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from navrl.config.schema import fail, is_int, is_number

ORCA_HEADING_MODES = ("controller", "direct")
CADRL_SORTING = ("closest_first", "closest_last")
CADRL_MAX_OTHERS = 19  # other-agent slots of the GA3C-CADRL network input


@dataclass
class StraightConfig:
    """Straight to the goal: proportional heading gain (1/s)."""

    name: str = "straight"
    heading_gain: float = 2.0


ORACLE_MODELS = ("pursuit", "lead", "blocker", "constant_velocity")


@dataclass
class SamplingPlannerConfig:
    """The predictive-sampling planners' keys (:class:`OracleConfig`, :class:`LidarPlannerConfig`).

    At every env step a planner tries a grid of constant commands (``n_speeds`` x ``n_turns`` over
    the robot's command box) for ``horizon_steps`` prediction steps of ``prediction_dt`` s,
    predicts the adversaries with each of ``models`` (scripted strategies, or constant velocity)
    and keeps the command whose worst model is best: a collision costs ``collision_cost``
    (earlier is worse), progress to the goal earns ``progress_weight`` per m, and clearance below
    ``margin`` m costs ``clearance_weight`` per m.
    """

    name: str = "oracle"
    n_speeds: int = 5
    n_turns: int = 7
    horizon_steps: int = 8
    prediction_dt: float = 0.2
    models: list[str] = field(default_factory=lambda: list(ORACLE_MODELS))
    collision_cost: float = 100.0
    progress_weight: float = 1.0
    margin: float = 0.3
    clearance_weight: float = 2.0


@dataclass
class OracleConfig(SamplingPlannerConfig):
    """The predictive-sampling planner with the privileged state: a ceiling, not a deployable
    robot. It reads every agent's exact pose and velocity and predicts the adversaries at their
    true v_max (keys: :class:`SamplingPlannerConfig`). ``sensing``: ``full`` plans against every
    adversary wherever it is; ``lidar_range`` only against those with a corner within the LIDAR's
    range (env.lidar.max_range) of the robot (occlusion ignored): the ceiling for a robot that
    sees no farther than its LIDAR.
    """

    sensing: str = "full"


@dataclass
class LidarPlannerConfig(SamplingPlannerConfig):
    """The oracle's planner on the robot's own senses: deployable (it reads LIDAR, goal, velocity).

    People are the scan's segments (neighbouring hits closer than ``segment_gap`` m) no wider than
    ``max_obstacle_width`` m, the nearest ``max_tracks`` of them, each a square of half size
    clamped to ``half_size`` m placed behind its hits; wider segments are static, the nearest
    ``static_points`` of their hits kept. A person's velocity is its displacement since the previous
    LIDAR frame; it is predicted by each of ``models`` at its observed speed clamped to
    ``speed_bounds`` (m/s) and faces the robot when slower than ``moving_speed``; a command's cost
    is its worst model's plus ``nominal_weight`` x its cost under constant velocity (the tie-break
    where every command fails the worst case). The planning keys (candidates, horizon, costs) are
    the oracle's (:class:`SamplingPlannerConfig`).
    """

    name: str = "lidar_planner"
    segment_gap: float = 0.3
    max_obstacle_width: float = 0.8
    half_size: list[float] = field(default_factory=lambda: [0.05, 0.2])
    max_tracks: int = 8
    static_points: int = 96
    speed_bounds: list[float] = field(default_factory=lambda: [0.5, 1.5])
    moving_speed: float = 0.1
    nominal_weight: float = 1.0
    # The strategies' predictions also try each person facing the robot (its heading is unseen).
    facing_twins: bool = True
    # A navigator policy (shipped name or path/to/policy.pt) whose deterministic command is kept
    # unless it scores guide_slack worse than the best candidate (a collision costs
    # collision_cost): the planner as a LIDAR safety filter on that policy. null: plan alone.
    guide: str | None = None
    guide_slack: float = 10.0
    # When the guide is overridden: "any": whenever it scores guide_slack worse; "safe": only by a
    # command that no model predicts to collide (where every command fails the worst case, e.g.
    # among robots that all look like chasers, the guide's manners are kept); "safe_nominal": also
    # where the guide's command collides under constant velocity and the planner's pick does not;
    # "escape": only where, after holding the guide's command for escape_steps prediction steps, no
    # candidate held for the rest of the horizon avoids every model's collision (the shield's test:
    # is there still a way out after this command?), and by a command no model predicts to collide.
    guide_override: str = "any"
    escape_steps: int = 1
    # Under the safe rules, where every command collides in the worst case: the guide still stands
    # unless it scores doomed_slack worse than the planner's pick (a collision one prediction step
    # later costs collision_cost / (2 horizon_steps) less). null: it always stands there.
    doomed_slack: float | None = None


ORACLE_SENSING = ("full", "lidar_range")
# Controllers that plan with the cell's own env and adversaries (``bind(game, adversary)``): they
# run in evaluation cells only, never as a teacher or as the frozen side of a training run.
CELL_ONLY_CONTROLLERS = ("clairvoyant",)
GUIDE_OVERRIDES = ("any", "safe", "safe_nominal", "escape")
CLAIRVOYANT_RISK = ("mean", "worst")


@dataclass
class ClairvoyantConfig:
    """A rollout planner whose model is the game itself: a ceiling, not a deployable robot.

    At every env step it branches each running episode into ``samples`` copies of every candidate
    (the exact state, loaded into its own copy of the env) and plays them ``horizon_steps`` env
    steps ahead with the cell's own adversary driver (the same networks or scripted strategies,
    fresh noise and sampled actions). A candidate holds one of the ``n_speeds`` x ``n_turns``
    constant commands for each of ``commit_steps`` steps (0: not at all), then heads straight for
    the goal. Cost, averaged over the samples: a collision ``collision_cost``, an arrival
    ``-arrival_bonus`` (both larger when earlier), ``-progress_weight`` per m towards the goal, and
    ``clearance_weight`` per m per s of clearance below ``margin`` m. ``risk`` combines a
    candidate's samples: ``mean`` (risk-neutral) or ``worst`` (the costliest sample). The rollouts
    never read the robot's LIDAR, so its copy scans ``lidar_beams`` beams.
    """

    name: str = "clairvoyant"
    n_speeds: int = 5
    n_turns: int = 7
    horizon_steps: int = 24
    commit_steps: list[int] = field(default_factory=lambda: [4, 24])
    samples: int = 2
    collision_cost: float = 100.0
    arrival_bonus: float = 20.0
    progress_weight: float = 1.0
    margin: float = 0.2
    clearance_weight: float = 2.0
    risk: str = "mean"
    lidar_beams: int = 1


@dataclass
class ORCAConfig:
    """ORCA (RVO2) velocities followed by a differential-drive adapter.

    ``heading=controller``: omega = heading_gain * err, v = |v_orca| * max(cos err, 0)^slowdown_power.
    ``heading=direct`` (the authors' variant, who set the heading straight to the ORCA velocity):
    omega = err / dt saturated at omega_max, v = |v_orca| whatever the heading error.
    """

    name: str = "orca"
    time_horizon: float = 2.0  # s, other agents (the authors' tau = 2 s)
    time_horizon_obst: float = 2.0  # s, walls, boxes and stopped robots
    neighbor_dist: float = 10.0  # m, centre to centre
    max_neighbors: int = 10
    radius_margin: float = 0.0  # m added to each circumscribed footprint radius
    goal_slowdown_distance: float = 1.0  # m: preferred speed v_max * min(1, distance / this)
    walls: bool = True  # arena walls and boxes as RVO2 obstacles
    # Random preferred-velocity perturbation (m/s, uniform direction, magnitude up to this), as
    # RVO2's own examples do to break the deadlock of perfectly symmetric scenes; 0 switches off.
    perturbation: float = 0.05
    seed: int = 0  # of the perturbation's generator
    heading: str = "controller"
    heading_gain: float = 4.0  # 1/s
    slowdown_power: float = 2.0


@dataclass
class CADRLConfig:
    """GA3C-CADRL (Everett, Chen, How 2018), IROS18 checkpoint; discrete actions -> unicycle.

    Action (speed fraction, heading change dtheta): v = fraction * v_max,
    omega = dtheta / turn_time saturated at omega_max (turn_time null: the env's dt). With
    omega_max = 1 rad/s any turn_time under 0.27 s saturates every non-zero dtheta (bang-bang
    turns); 0.5 s keeps the +-pi/12 and +-pi/6 actions apart (0.52 and 1 rad/s).
    Other agents are fed closest last (the IROS18 paper's order, the one this checkpoint does best
    with); gym-collision-avoidance's Config defaults to closest_first.
    """

    name: str = "cadrl"
    max_others: int = CADRL_MAX_OTHERS
    sorting: str = "closest_last"
    sensing_horizon: float = math.inf  # m, centre to centre
    turn_time: float | None = 0.5  # s
    weights: str | None = None  # .npz path; null: the shipped IROS18 weights


def _positive(prefix: str, name: str, value: Any, *, allow_inf: bool = False, zero: bool = False) -> None:
    ok = is_number(value) and (value >= 0 if zero else value > 0) and (allow_inf or math.isfinite(value))
    if not ok:
        fail(f"{prefix}.{name}", value, ("[0" if zero else "(0") + (", inf]" if allow_inf else ", inf)"))


def validate_straight(cfg: StraightConfig, prefix: str = "controller") -> StraightConfig:
    """Checks a StraightConfig (raises ConfigError naming the key); returns it."""
    _positive(prefix, "heading_gain", cfg.heading_gain)
    return cfg


def _validate_sampling(cfg: SamplingPlannerConfig, prefix: str) -> None:
    """Checks the keys of :class:`SamplingPlannerConfig` (raises ConfigError naming the key)."""
    for name in ("n_speeds", "n_turns", "horizon_steps"):
        value = getattr(cfg, name)
        if not is_int(value) or value < 1:
            fail(f"{prefix}.{name}", value, "an integer >= 1")
    for name in ("prediction_dt", "collision_cost", "progress_weight"):
        _positive(prefix, name, getattr(cfg, name))
    for name in ("margin", "clearance_weight"):
        _positive(prefix, name, getattr(cfg, name), zero=True)
    if not cfg.models or any(m not in ORACLE_MODELS for m in cfg.models):
        fail(f"{prefix}.models", cfg.models, f"a non-empty subset of {list(ORACLE_MODELS)}")


def validate_oracle(cfg: OracleConfig, prefix: str = "controller") -> OracleConfig:
    """Checks an OracleConfig (raises ConfigError naming the key); returns it."""
    _validate_sampling(cfg, prefix)
    if cfg.sensing not in ORACLE_SENSING:
        fail(f"{prefix}.sensing", cfg.sensing, f"one of {list(ORACLE_SENSING)}")
    return cfg


def validate_lidar_planner(cfg: LidarPlannerConfig, prefix: str = "controller") -> LidarPlannerConfig:
    """Checks a LidarPlannerConfig (raises ConfigError naming the key); returns it."""
    _validate_sampling(cfg, prefix)
    for name in ("max_tracks", "static_points"):
        value = getattr(cfg, name)
        if not is_int(value) or value < 1:
            fail(f"{prefix}.{name}", value, "an integer >= 1")
    for name in ("segment_gap", "max_obstacle_width"):
        _positive(prefix, name, getattr(cfg, name))
    for name in ("moving_speed", "nominal_weight", "guide_slack"):
        _positive(prefix, name, getattr(cfg, name), zero=True)
    if cfg.guide_override not in GUIDE_OVERRIDES:
        fail(f"{prefix}.guide_override", cfg.guide_override, f"one of {list(GUIDE_OVERRIDES)}")
    if not is_int(cfg.escape_steps) or not 1 <= cfg.escape_steps <= cfg.horizon_steps:
        fail(
            f"{prefix}.escape_steps",
            cfg.escape_steps,
            f"an integer in [1, horizon_steps = {cfg.horizon_steps}]",
        )
    if cfg.doomed_slack is not None:
        _positive(prefix, "doomed_slack", cfg.doomed_slack, zero=True)
        if cfg.guide_override not in ("safe", "safe_nominal"):
            fail(
                f"{prefix}.doomed_slack",
                cfg.doomed_slack,
                "null unless guide_override is safe or safe_nominal",
            )
    for name in ("half_size", "speed_bounds"):
        pair = list(getattr(cfg, name))
        if len(pair) != 2 or not all(is_number(x) for x in pair) or not 0 <= pair[0] <= pair[1]:
            fail(f"{prefix}.{name}", pair, "[low, high] with 0 <= low <= high")
    return cfg


def validate_clairvoyant(cfg: ClairvoyantConfig, prefix: str = "controller") -> ClairvoyantConfig:
    """Checks a ClairvoyantConfig (raises ConfigError naming the key); returns it."""
    for name in ("n_speeds", "n_turns", "horizon_steps", "samples", "lidar_beams"):
        value = getattr(cfg, name)
        if not is_int(value) or value < 1:
            fail(f"{prefix}.{name}", value, "an integer >= 1")
    commits = list(cfg.commit_steps)
    if not commits or any(not is_int(c) or not 0 <= c <= cfg.horizon_steps for c in commits):
        fail(
            f"{prefix}.commit_steps",
            commits,
            f"a non-empty list of integers in [0, horizon_steps={cfg.horizon_steps}]",
        )
    for name in ("collision_cost", "progress_weight"):
        _positive(prefix, name, getattr(cfg, name))
    for name in ("arrival_bonus", "margin", "clearance_weight"):
        _positive(prefix, name, getattr(cfg, name), zero=True)
    if cfg.risk not in CLAIRVOYANT_RISK:
        fail(f"{prefix}.risk", cfg.risk, f"one of {list(CLAIRVOYANT_RISK)}")
    return cfg


def validate_orca(cfg: ORCAConfig, prefix: str = "controller") -> ORCAConfig:
    """Checks an ORCAConfig (raises ConfigError naming the key); returns it."""
    for name in ("time_horizon", "time_horizon_obst", "neighbor_dist", "heading_gain"):
        _positive(prefix, name, getattr(cfg, name))
    _positive(prefix, "goal_slowdown_distance", cfg.goal_slowdown_distance, zero=True)
    _positive(prefix, "radius_margin", cfg.radius_margin, zero=True)
    _positive(prefix, "slowdown_power", cfg.slowdown_power, zero=True)
    _positive(prefix, "perturbation", cfg.perturbation, zero=True)
    if not is_int(cfg.seed):
        fail(f"{prefix}.seed", cfg.seed, "an integer")
    if not is_int(cfg.max_neighbors) or cfg.max_neighbors < 1:
        fail(f"{prefix}.max_neighbors", cfg.max_neighbors, "an integer >= 1")
    if cfg.heading not in ORCA_HEADING_MODES:
        fail(f"{prefix}.heading", cfg.heading, f"one of {list(ORCA_HEADING_MODES)}")
    if not isinstance(cfg.walls, bool):
        fail(f"{prefix}.walls", cfg.walls, "true or false")
    return cfg


def validate_cadrl(cfg: CADRLConfig, prefix: str = "controller") -> CADRLConfig:
    """Checks a CADRLConfig (raises ConfigError naming the key); returns it."""
    m = cfg.max_others
    if not is_int(m) or not 1 <= m <= CADRL_MAX_OTHERS:
        fail(f"{prefix}.max_others", m, f"an integer in [1, {CADRL_MAX_OTHERS}] (the network's slots)")
    if cfg.sorting not in CADRL_SORTING:
        fail(f"{prefix}.sorting", cfg.sorting, f"one of {list(CADRL_SORTING)}")
    _positive(prefix, "sensing_horizon", cfg.sensing_horizon, allow_inf=True)
    if cfg.turn_time is not None:
        _positive(prefix, "turn_time", cfg.turn_time)
    if cfg.weights is not None and not isinstance(cfg.weights, str):
        fail(f"{prefix}.weights", cfg.weights, "a path to an .npz file or null")
    return cfg
