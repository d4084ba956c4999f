"""Raw sensor data -> the policy's observation: LaserScan ranges to navrl's LIDAR layout, goal to polar.

navrl's LIDAR (docs/design.md): ``n_beams`` beams, beam i at ``2*pi*i/n_beams`` from straight ahead,
counter-clockwise, readings in [0, max_range] m, ``max_range`` where nothing is hit. A ROS LaserScan
has any beam count, ``angle_min`` and ``angle_increment`` (negative for clockwise scanners) and
marks missing readings in sensor-specific ways; :func:`clean_ranges` and :class:`ScanResampler`
map it onto that layout.
"""

from __future__ import annotations

import math

import numpy as np
import torch
from torch import Tensor


def clean_ranges(ranges: Tensor, range_min: float, sensor_range_max: float, max_range: float) -> Tensor:
    """ranges [*, M] m as the sensor reports them -> [*, M] m in [range_min or 0, max_range].

    * ``+inf``, NaN, 0, finite readings below ``range_min`` and above ``sensor_range_max`` become
      ``max_range``. They mean "no echo": REP 117 reserves +inf for "nothing in range" and NaN for an
      erroneous reading, and says values outside [range_min, range_max] must be discarded; the LDS-01
      driver publishes 0 where no echo came back (open space beyond 3.5 m, or a dark or glancing
      surface). The simulator's LIDAR reports ``max_range`` where nothing is hit, so this is what the
      policy saw in training for "free". An obstacle within the LDS-01's 0.12 m would be inside the
      Waffle Pi's footprint, so a reading that close is noise (dust, the robot's own parts).
    * ``-inf`` (REP 117: "too close to measure") becomes ``range_min``: something is touching the robot.
    * Everything is finally clipped to [0, max_range] (the training LIDAR's clip).
    """
    no_echo = torch.isnan(ranges) | (ranges < range_min) | (ranges > sensor_range_max)
    out = torch.where(no_echo, torch.full_like(ranges, max_range), ranges)
    out = torch.where(ranges == -math.inf, torch.full_like(ranges, range_min), out)
    return out.clamp(0.0, max_range)


class ScanResampler:
    """Maps M readings at ``angle_min + j * angle_increment`` (+ ``yaw_offset``) onto ``n_beams`` bins.

    Output beam i covers the angles within half a bin of ``2*pi*i/n_beams``. Each bin takes the
    minimum of the input readings that fall in it (a denser scan, e.g. 720 beams, never hides the
    nearest obstacle), and a bin that no reading falls in (a sparser scan) takes the angularly
    nearest reading (a scanner with less than 360 deg of view repeats its edge readings over the
    blind sector rather than calling it free). Index maps are computed once per scan geometry.
    """

    def __init__(
        self,
        n_in: int,
        angle_min: float,
        angle_increment: float,
        n_beams: int = 360,
        yaw_offset: float = 0.0,
    ) -> None:
        if n_in < 1 or n_beams < 1:
            raise ValueError(f"need at least one beam in and out, got n_in={n_in}, n_beams={n_beams}")
        if not math.isfinite(angle_increment) or angle_increment == 0:
            raise ValueError(f"angle_increment must be finite and non-zero, got {angle_increment}")
        if not (math.isfinite(angle_min) and math.isfinite(yaw_offset)):
            raise ValueError(f"angle_min and yaw_offset must be finite, got {angle_min}, {yaw_offset}")
        self.geometry = (int(n_in), float(angle_min), float(angle_increment))
        self.n_beams = int(n_beams)
        width = 2 * math.pi / n_beams
        # float64 for the index maps: 720 * 0.5 deg must land on exact bins.
        angles = yaw_offset + angle_min + angle_increment * np.arange(n_in, dtype=np.float64)
        self.bin_of_reading = torch.from_numpy(np.round(np.mod(angles, 2 * math.pi) / width).astype(np.int64))
        self.bin_of_reading %= n_beams
        centres = width * np.arange(n_beams, dtype=np.float64)
        self.nearest_reading = torch.from_numpy(_nearest_on_circle(centres, angles))

    def matches(self, n_in: int, angle_min: float, angle_increment: float) -> bool:
        """Whether this resampler was built for that scan geometry."""
        return self.geometry == (int(n_in), float(angle_min), float(angle_increment))

    def __call__(self, ranges: Tensor) -> Tensor:
        """ranges [*, M] m (cleaned) -> [*, n_beams] m, beam 0 ahead, counter-clockwise."""
        if ranges.shape[-1] != self.geometry[0]:
            raise ValueError(f"expected {self.geometry[0]} readings, got {ranges.shape[-1]}")
        index = self.bin_of_reading.to(ranges.device).expand_as(ranges)
        binned = torch.full(
            (*ranges.shape[:-1], self.n_beams), math.inf, dtype=ranges.dtype, device=ranges.device
        )
        binned = binned.scatter_reduce(-1, index, ranges, reduce="amin")
        nearest = ranges[..., self.nearest_reading.to(ranges.device)]
        return torch.minimum(binned, nearest)


def _nearest_on_circle(targets: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Index of the angularly nearest of ``angles [M]`` (rad) to each of ``targets [T]`` (rad, in
    [0, 2 pi)), the lowest index on ties.

    Sorted neighbours instead of a [T, M] distance matrix: memory and time stay O((T + M) log M)
    for scans of any length (a million-reading message once asked for gigabytes here).
    """
    wrapped = np.mod(angles, 2 * math.pi)
    order = np.argsort(wrapped, kind="stable")  # equal angles keep index order: run starts are lowest
    ring = wrapped[order]
    m = ring.shape[0]
    after = np.searchsorted(ring, targets, side="left")
    before = (after - 1) % m  # the ring wraps: before the first is the last
    after %= m
    picks = []
    for side in (before, after):
        first = np.searchsorted(ring, ring[side], side="left")  # first of a run of equal angles
        idx = order[first]
        picks.append((np.abs(np.angle(np.exp(1j * (targets - angles[idx])))), idx))
    (gap_b, idx_b), (gap_a, idx_a) = picks
    take_b = (gap_b < gap_a) | ((gap_b == gap_a) & (idx_b < idx_a))
    return np.where(take_b, idx_b, idx_a).astype(np.int64)


def wrap_angle(angle: float) -> float:
    """Angle (rad) wrapped into (-pi, pi]."""
    wrapped = math.atan2(math.sin(angle), math.cos(angle))
    return math.pi if wrapped == -math.pi else wrapped


def goal_polar(x: float, y: float, yaw: float, goal_x: float, goal_y: float) -> tuple[float, float]:
    """Goal (m, odom frame) seen from pose (x, y m, yaw rad) -> (distance m, bearing rad in (-pi, pi])."""
    dx, dy = goal_x - x, goal_y - y
    return math.hypot(dx, dy), wrap_angle(math.atan2(dy, dx) - yaw)


def yaw_from_quaternion(qx: float, qy: float, qz: float, qw: float) -> float:
    """Heading (rad, about +z) of an orientation quaternion (x, y, z, w), as in nav_msgs/Odometry."""
    return math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
