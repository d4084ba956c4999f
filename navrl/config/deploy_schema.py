"""Typed config of the robot-side controller and ROS 2 node (``conf/deploy/*.yaml``).

Loaded with :func:`load_deploy` (OmegaConf merge onto the dataclass, then :func:`validate_deploy`),
without Hydra: the node runs on the robot, not from a training sweep. Nothing here imports the rest
of navrl.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from omegaconf import OmegaConf

from navrl.config.schema import fail, is_int, is_number

# The planner presets a deployed policy may be guarded by (navrl/deploy/guard.py).
DEPLOY_GUARDS = ("lidar_guard", "lidar_planner")


@dataclass
class DeployConfig:
    """TurtleBot3 Waffle Pi with an LDS-01 by default (SI units: m, s, rad)."""

    # Exported policy (navrl-export): the .onnx or .ts.pt file; its metadata is <stem>.json beside it.
    policy: str = "exported/navigator.onnx"
    # Robot command limits: the real Waffle Pi's 0.26 m/s and 1.82 rad/s (1.0 and 1.0 in the paper).
    v_max: float = 0.26
    omega_max: float = 1.82
    # Command = speed_scale * policy action, for v and omega alike: the same path as in training,
    # traversed speed_scale times as fast (0.26 maps the paper's 1 m/s onto the real 0.26 m/s).
    speed_scale: float = 0.26
    # Stop (publish zero) once the goal is this close, m (training's rewards.goal_radius is 0.5).
    goal_tolerance: float = 0.2
    # LIDAR: readings below range_min are invalid (LDS-01: 0.12 m), above sensor_range_max no return.
    range_min: float = 0.12
    sensor_range_max: float = 3.5
    # Heading of the scan frame relative to the base frame, rad (0 for base_scan on a TurtleBot3).
    scan_yaw_offset: float = 0.0
    # Spacing of the stacked LIDAR frames, s; null: the training dt / speed_scale (same motion per frame).
    frame_interval_s: float | None = None
    # ROS 2 node: timer rate, and how old a scan / odometry may be before it publishes zero.
    control_rate_hz: float = 50.0
    scan_timeout_s: float = 0.5
    odom_timeout_s: float = 0.5
    threads: int = 1  # intra-op threads of the policy runtime
    # A LIDAR guard on the policy's command (navrl/deploy/guard.py): null, or a planner preset with
    # the policy as its guide: lidar_guard (overridden only by commands predicted collision-free;
    # ~7-13 ms a command on one x86 core, docs/results.md "Session 45") or lidar_planner; its
    # options (a dict of controller keys, e.g. {guide_override: escape}) in guard_options.
    guard: str | None = None
    guard_options: dict[str, Any] = field(default_factory=dict)
    # false: the guard plans once per scan (the only input it reads that changes between scans is
    # the odometry), its override held until the next one; true: at every command (50 Hz).
    guard_each_command: bool = False
    scan_topic: str = "/scan"
    odom_topic: str = "/odom"
    goal_topic: str = "/goal_pose"
    cmd_topic: str = "/cmd_vel"


def _positive(key: str, value: Any, high: float = math.inf) -> None:
    if not (is_number(value) and math.isfinite(value) and 0 < value <= high):
        fail(key, value, f"a number in (0, {high}]")


def validate_deploy(cfg: DeployConfig, prefix: str = "deploy") -> DeployConfig:
    """Checks every DeployConfig value; raises ConfigError naming the key; returns cfg for chaining."""
    _positive(f"{prefix}.v_max", cfg.v_max, 10.0)
    _positive(f"{prefix}.omega_max", cfg.omega_max, 20.0)
    _positive(f"{prefix}.speed_scale", cfg.speed_scale, 10.0)
    _positive(f"{prefix}.goal_tolerance", cfg.goal_tolerance, 10.0)
    _positive(f"{prefix}.range_min", cfg.range_min, 10.0)
    _positive(f"{prefix}.sensor_range_max", cfg.sensor_range_max, 1000.0)
    if cfg.range_min >= cfg.sensor_range_max:
        fail(f"{prefix}.range_min", cfg.range_min, f"below sensor_range_max={cfg.sensor_range_max}")
    yaw = cfg.scan_yaw_offset
    if isinstance(yaw, bool) or not isinstance(yaw, int | float) or not -math.pi <= yaw <= math.pi:
        fail(f"{prefix}.scan_yaw_offset", yaw, "a number in [-pi, pi]")
    if cfg.frame_interval_s is not None:
        _positive(f"{prefix}.frame_interval_s", cfg.frame_interval_s, 10.0)
    _positive(f"{prefix}.control_rate_hz", cfg.control_rate_hz, 1000.0)
    _positive(f"{prefix}.scan_timeout_s", cfg.scan_timeout_s, 60.0)
    _positive(f"{prefix}.odom_timeout_s", cfg.odom_timeout_s, 60.0)
    if not is_int(cfg.threads) or cfg.threads < 1:
        fail(f"{prefix}.threads", cfg.threads, "an integer >= 1")
    if cfg.guard is not None and cfg.guard not in DEPLOY_GUARDS:
        fail(f"{prefix}.guard", cfg.guard, f"null or one of {list(DEPLOY_GUARDS)}")
    if cfg.guard is None and cfg.guard_options:
        fail(f"{prefix}.guard_options", dict(cfg.guard_options), "empty without a guard")
    if not str(cfg.policy).endswith((".onnx", ".pt")):
        fail(f"{prefix}.policy", cfg.policy, "an exported .onnx or .ts.pt file (navrl-export)")
    for name in ("scan_topic", "odom_topic", "goal_topic", "cmd_topic"):
        if not getattr(cfg, name):
            fail(f"{prefix}.{name}", getattr(cfg, name), "a non-empty ROS topic name")
    return cfg


def load_deploy(path: str | os.PathLike | None = None, overrides: list[str] | None = None) -> DeployConfig:
    """DeployConfig from a YAML file (default: the dataclass defaults) and ``key=value`` overrides."""
    merged = OmegaConf.structured(DeployConfig)
    if path is not None:
        merged = OmegaConf.merge(merged, OmegaConf.load(Path(path)))
    if overrides:
        merged = OmegaConf.merge(merged, OmegaConf.from_dotlist(list(overrides)))
    return validate_deploy(OmegaConf.to_object(merged))
