"""Scan-to-command controller: LaserScan ranges + odometry + goal -> (v, omega) for the robot.

Pure torch/numpy (no ROS). Scans and commands run at their own rates: :meth:`ScanController.observe_scan`
at the LIDAR's (LDS-01: 5 Hz), :meth:`ScanController.command` at the control rate (50 Hz).

Speeds: the policy was trained in the action box of its metadata (the paper's 1 m/s, 1 rad/s).
The robot gets ``speed_scale * action`` for v and omega alike (the trained path, traversed
``speed_scale`` times as fast), clamped to ``v_max`` / ``omega_max``; the velocity the policy sees
is the odometry divided by ``speed_scale`` (back in its own units). The stacked LIDAR frames are
``frame_interval`` apart (default: the training ``dt / speed_scale``, the same robot motion between
frames as in training); the newest frame is always the latest scan.

Example:
    >>> ctl = ScanController.from_config(load_deploy("conf/deploy/turtlebot3.yaml"))
    >>> ctl.observe_scan(scan.ranges, scan.angle_min, scan.angle_increment, stamp=t)
    >>> v, omega = ctl.command(Odometry2D(x, y, yaw, v, omega), goal=(gx, gy))
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import NamedTuple

import numpy as np
import torch
from numpy.typing import ArrayLike

from navrl.config.deploy_schema import DeployConfig, validate_deploy
from navrl.deploy.policy import PolicyMeta
from navrl.deploy.preprocess import ScanResampler, clean_ranges, goal_polar
from navrl.deploy.runtime import PolicyRunner, load_runner

# A scan this fraction of frame_interval early still starts a new frame (stamp jitter margin).
FRAME_JITTER = 0.25


class Odometry2D(NamedTuple):
    """Planar odometry: pose (x, y m, yaw rad) in the odom frame, velocity (v m/s, omega rad/s)."""

    x: float
    y: float
    yaw: float
    v: float = 0.0
    omega: float = 0.0


def metadata_path(policy: str | Path) -> Path:
    """``exported/navigator.onnx`` or ``exported/navigator.ts.pt`` -> ``exported/navigator.json``."""
    path = Path(policy)
    name = path.name.removesuffix(".onnx").removesuffix(".pt").removesuffix(".ts")
    return path.with_name(f"{name}.json")


class ScanController:
    """(scans, odometry, goal) -> clamped (v m/s, omega rad/s), keeping the policy's frame stack."""

    def __init__(self, policy: PolicyRunner, meta: PolicyMeta, cfg: DeployConfig | None = None) -> None:
        self.policy, self.meta = policy, meta
        self.cfg = validate_deploy(cfg if cfg is not None else DeployConfig())
        c = self.cfg
        self.frame_interval = (
            c.frame_interval_s if c.frame_interval_s is not None else meta.dt / c.speed_scale
        )
        self.policy_low = torch.tensor(meta.action_low, dtype=torch.float32)
        self.policy_high = torch.tensor(meta.action_high, dtype=torch.float32)
        self.robot_limit = torch.tensor([c.v_max, c.omega_max], dtype=torch.float32)
        self._resampler: ScanResampler | None = None
        self.guard = None
        if self.cfg.guard is not None:
            from navrl.deploy.guard import ScanGuard  # the planner's imports only where it is used

            self.guard = ScanGuard(meta, self.cfg.guard, dict(self.cfg.guard_options))
        self.reset()

    @classmethod
    def from_config(cls, cfg: DeployConfig) -> ScanController:
        """Loads ``cfg.policy`` (.onnx or .ts.pt) and the metadata JSON beside it."""
        meta = PolicyMeta.from_json(metadata_path(cfg.policy))
        return cls(load_runner(cfg.policy, cfg.threads), meta, cfg)

    def reset(self) -> None:
        """Forgets the frame stack (the next scan fills every frame, as the env does at reset)."""
        self.frames: torch.Tensor | None = None  # [F, R] m, oldest first
        self._last_push = -float("inf")
        self._guard_due = True  # the guard plans on the next command (a new scan came)
        self._override: torch.Tensor | None = None  # the guard's command until the next scan

    def preprocess_scan(self, ranges: ArrayLike, angle_min: float, angle_increment: float) -> torch.Tensor:
        """Raw LaserScan ranges [M] -> one frame [R] m in navrl's LIDAR layout (see preprocess.py)."""
        if isinstance(ranges, torch.Tensor):
            raw = ranges.detach().to(device="cpu", dtype=torch.float32)
        else:  # a copy: ROS buffers are read-only
            try:  # readings beyond float32 become inf, which clean_ranges reads as "no echo"
                with np.errstate(over="ignore"):
                    raw = torch.from_numpy(np.array(ranges, dtype=np.float32))
            except (TypeError, ValueError) as err:
                raise ValueError(f"scan ranges must be numbers: {err}") from err
        if raw.ndim != 1 or raw.shape[0] < 1:
            raise ValueError(f"scan ranges must be a non-empty list of readings, got shape {list(raw.shape)}")
        if bool(torch.isnan(raw).all()):  # REP 117: NaN is an erroneous reading, not free space
            raise ValueError("every reading of the scan is NaN (LIDAR fault)")
        n = raw.shape[-1]
        if self._resampler is None or not self._resampler.matches(n, angle_min, angle_increment):
            self._resampler = ScanResampler(
                n, angle_min, angle_increment, self.meta.n_beams, self.cfg.scan_yaw_offset
            )
        c = self.cfg
        return self._resampler(clean_ranges(raw, c.range_min, c.sensor_range_max, self.meta.max_range))

    def observe_scan(self, ranges: ArrayLike, angle_min: float, angle_increment: float, stamp: float) -> None:
        """Adds a scan taken at ``stamp`` (s): a new frame once ``frame_interval`` has passed, else it
        replaces the newest frame. The first scan (or one older than the last frame) fills the stack.
        Raises ValueError for a malformed scan (the frame stack is left as it was)."""
        if not math.isfinite(stamp):
            raise ValueError(f"scan stamp must be finite, got {stamp}")
        frame = self.preprocess_scan(ranges, angle_min, angle_increment)
        self._guard_due = True
        if self.frames is None or stamp < self._last_push:
            self.frames = frame.expand(self.meta.n_frames, -1).clone()
            self._last_push = stamp
        elif stamp - self._last_push >= (1 - FRAME_JITTER) * self.frame_interval:
            self.frames = torch.cat((self.frames[1:], frame[None]))
            self._last_push = stamp
        else:
            self.frames[-1] = frame

    def observation(self, odom: Odometry2D, goal: tuple[float, float]) -> tuple[torch.Tensor, ...]:
        """Policy inputs (lidar [1, F, R] m, goal_polar [1, 2], velocity [1, 2] in policy units)."""
        if self.frames is None:
            raise RuntimeError("no scan observed yet: call observe_scan first")
        polar = torch.tensor([goal_polar(odom.x, odom.y, odom.yaw, *goal)], dtype=torch.float32)
        velocity = torch.tensor([[odom.v, odom.omega]], dtype=torch.float32) / self.cfg.speed_scale
        velocity = torch.minimum(torch.maximum(velocity, self.policy_low), self.policy_high)
        return self.frames[None], polar, velocity

    def to_robot(self, action: torch.Tensor) -> tuple[float, float]:
        """Policy action [2] (policy units) -> robot command (v m/s, omega rad/s) within its limits;
        (0, 0) for a non-finite action (clamping would turn NaN into NaN and inf into full speed)."""
        action = action.reshape(2)
        if not bool(torch.isfinite(action).all()):
            return 0.0, 0.0
        command = (action * self.cfg.speed_scale).clamp(-self.robot_limit, self.robot_limit)
        return float(command[0]), float(command[1])

    def command(self, odom: Odometry2D, goal: tuple[float, float] | None) -> tuple[float, float]:
        """(v m/s, omega rad/s) for the robot (the policy's command, through ``guard`` if set): zero
        without a scan or goal, within goal_tolerance, or when the odometry or the goal holds NaN
        or inf."""
        if self.frames is None or goal is None:
            return 0.0, 0.0
        if not all(math.isfinite(float(x)) for x in (*odom, *goal)):
            return 0.0, 0.0
        if goal_polar(odom.x, odom.y, odom.yaw, *goal)[0] <= self.cfg.goal_tolerance:
            return 0.0, 0.0
        inputs = self.observation(odom, goal)
        action = self.policy(*inputs)
        if self.guard is not None:
            if self.cfg.guard_each_command or self._guard_due:
                guarded = self.guard(*inputs, action)
                # Between scans the planner sees nothing new: an override holds until the next
                # scan, and where it kept the policy's command the policy keeps steering.
                self._override = None if torch.equal(guarded, action.to(guarded.dtype)) else guarded
                self._guard_due = False
            if self._override is not None:
                action = self._override
        return self.to_robot(action)

    def step(
        self,
        ranges: ArrayLike,
        angle_min: float,
        angle_increment: float,
        stamp: float,
        odom: Odometry2D,
        goal: tuple[float, float] | None,
    ) -> tuple[float, float]:
        """observe_scan + command in one call (one scan per control step, e.g. replaying a bag)."""
        self.observe_scan(ranges, angle_min, angle_increment, stamp)
        return self.command(odom, goal)
