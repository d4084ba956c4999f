"""Obstacles from the robot's own LIDAR frames: segments, centres, sizes and velocities.

What a robot can know of the people around it without the simulator's state: each scan is cut
into segments (neighbouring beams whose hits lie within ``segment_gap`` m of each other); a
segment no wider than ``max_obstacle_width`` is a person (a square of the adversary sizes), its
centre put half its size behind the hit points' centroid along the line of sight; wider ones are
static (walls, obstacles, a packed crowd) and kept as points. A person's velocity comes from the
nearest person of the previous frame, moved into the current robot frame by the robot's own
motion over that step (its velocity observation: the command it drove). Batched over ``[B, ...]``; pure torch.

Frames: ``scan [B, F, R]`` m, oldest first, beam r along heading + 2 pi r / R (the env's layout).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor

from navrl.sim.lidar import beam_angles


@dataclass
class Segments:
    """Per-segment summaries of one scan, the nearest ``S`` first: ``centroid [B, S, 2]`` m (hit
    points' mean, robot frame), ``chord [B, S]`` m (first to last hit), ``nearest [B, S]`` m
    (closest hit), ``present [B, S]`` bool; ``label [B, R]`` long: each beam's slot (-1: no hit or
    not among the S)."""

    centroid: Tensor
    chord: Tensor
    nearest: Tensor
    present: Tensor
    label: Tensor


@dataclass
class Tracks:
    """People and static points around the robot, in its current frame: ``position [B, S, 2]`` m
    (centres), ``velocity [B, S, 2]`` m/s (world-frame motion expressed in the robot frame),
    ``half_size [B, S]`` m, ``present [B, S]`` bool; ``static [B, R, 2]`` m and
    ``static_present [B, R]`` bool: the hits of wide segments; ``slot [B, R]`` long: each hit's
    person (-1: none)."""

    position: Tensor
    velocity: Tensor
    half_size: Tensor
    present: Tensor
    static: Tensor
    static_present: Tensor
    slot: Tensor


def scan_points(scan: Tensor, max_range: float) -> tuple[Tensor, Tensor]:
    """One scan ``[B, R]`` m -> hit points ``[B, R, 2]`` m in the sensor frame and ``hit [B, R]``
    (a reading below max_range: "no return" reads max_range)."""
    angle = beam_angles(scan.shape[-1], scan.dtype, scan.device)
    points = scan[..., None] * torch.stack((angle.cos(), angle.sin()), -1)
    return points, scan < max_range - 1e-3


def segment_scan(scan: Tensor, max_range: float, segment_gap: float, max_segments: int) -> Segments:
    """Cuts each scan ``[B, R]`` m into segments of neighbouring hits closer than ``segment_gap`` m
    (the ring closes: beam R-1 neighbours beam 0) and keeps the ``max_segments`` nearest."""
    points, hit = scan_points(scan, max_range)
    b, r = scan.shape
    previous = torch.roll(points, 1, dims=-2)
    joined = hit & torch.roll(hit, 1, dims=-1)
    joined &= torch.linalg.vector_norm(points - previous, dim=-1) < segment_gap
    start = hit & ~joined
    # A ring of joined hits with no start (a closed room wall): beam 0 starts it.
    ring = hit.any(-1) & ~start.any(-1)
    start[:, 0] |= ring & hit[:, 0]
    # Roll each row so that it begins at a start: segments then never wrap round beam 0.
    first = start.to(torch.uint8).argmax(-1)  # [B]
    order = (torch.arange(r, device=scan.device) + first[:, None]) % r  # [B, R] original beam index
    hit_o, start_o = hit.gather(1, order), start.gather(1, order)
    pts_o = points.gather(1, order[..., None].expand(b, r, 2))
    rng_o = scan.gather(1, order)
    seg = torch.cumsum(start_o.long(), -1) - 1  # [B, R] segment number along the rolled scan
    seg = torch.where(hit_o, seg, torch.full_like(seg, r))  # misses go to a dump slot r
    slots = r + 1
    ones = hit_o.to(scan.dtype)
    count = torch.zeros(b, slots, dtype=scan.dtype, device=scan.device).scatter_add_(1, seg, ones)
    total = torch.zeros(b, slots, 2, dtype=scan.dtype, device=scan.device)
    total.scatter_add_(1, seg[..., None].expand(b, r, 2), pts_o * ones[..., None])
    index = torch.arange(r, device=scan.device).expand(b, r)
    long = {"dtype": torch.long, "device": scan.device}
    lo = torch.full((b, slots), r, **long).scatter_reduce_(1, seg, index, "amin")
    hi = torch.full((b, slots), -1, **long).scatter_reduce_(1, seg, index, "amax")
    big = torch.full((b, slots), float("inf"), dtype=scan.dtype, device=scan.device)
    nearest = big.scatter_reduce_(1, seg, torch.where(hit_o, rng_o, torch.inf), "amin")
    count, total, lo, hi, nearest = count[:, :r], total[:, :r], lo[:, :r], hi[:, :r], nearest[:, :r]
    exists = count > 0
    s = min(max_segments, r)
    pick = torch.where(exists, nearest, torch.inf).topk(s, dim=-1, largest=False).indices  # [B, S]
    present = exists.gather(1, pick)
    centroid = (total / count.clamp_min(1.0)[..., None]).gather(1, pick[..., None].expand(b, s, 2))
    first_pt = pts_o.gather(1, lo.clamp(0, r - 1).gather(1, pick)[..., None].expand(b, s, 2))
    last_pt = pts_o.gather(1, hi.clamp(0, r - 1).gather(1, pick)[..., None].expand(b, s, 2))
    chord = torch.linalg.vector_norm(last_pt - first_pt, dim=-1)
    # Each rolled beam's slot among the S kept (-1 elsewhere), put back in beam order.
    slot_of = torch.full((b, r + 1), -1, dtype=torch.long, device=scan.device)
    kept = torch.where(present, pick, torch.full_like(pick, r))
    slot_of.scatter_(1, kept, torch.arange(s, device=scan.device).expand(b, s))
    slot_of[:, r] = -1
    label_o = slot_of.gather(1, seg)
    label = torch.full_like(label_o, -1).scatter_(1, order, label_o)
    return Segments(centroid, chord, nearest.gather(1, pick), present, label)


def past_to_current(points: Tensor, velocity: Tensor, span: float) -> Tensor:
    """Points ``[B, S, 2]`` m in the robot frame of ``span`` s ago -> the current robot frame, the
    robot having driven ``velocity [B, 2]`` (v m/s, omega rad/s) all that while."""
    v, w = velocity[:, 0], velocity[:, 1]
    turn = w * span
    small = w.abs() < 1e-6
    safe_w = torch.where(small, torch.ones_like(w), w)
    dx = torch.where(small, v * span, v * torch.sin(turn) / safe_w)
    dy = torch.where(small, torch.zeros_like(v), v * (1 - torch.cos(turn)) / safe_w)
    shifted = points - torch.stack((dx, dy), -1)[:, None]
    c, s = torch.cos(-turn)[:, None], torch.sin(-turn)[:, None]
    x, y = shifted[..., 0], shifted[..., 1]
    return torch.stack((c * x - s * y, s * x + c * y), -1)


def _centres(
    seg: Segments, half_bounds: tuple[float, float], max_width: float
) -> tuple[Tensor, Tensor, Tensor]:
    """People among segments: centres ``[B, S, 2]`` m, half sizes ``[B, S]`` m, ``person [B, S]``."""
    half = (seg.chord / 2).clamp(*half_bounds)
    sight = seg.centroid / torch.linalg.vector_norm(seg.centroid, dim=-1, keepdim=True).clamp_min(1e-6)
    person = seg.present & (seg.chord <= max_width)
    return seg.centroid + sight * half[..., None], half, person


def track_obstacles(
    scan: Tensor,
    velocity: Tensor,
    dt: float,
    max_range: float,
    *,
    segment_gap: float,
    max_obstacle_width: float,
    half_size: tuple[float, float],
    max_tracks: int,
    gate_speed: float,
) -> Tracks:
    """People and static points from LIDAR frames ``scan [B, F, R]`` (m, oldest first, ``dt`` s
    apart) and the robot's ``velocity [B, 2]`` (v, omega) over the last step. A person's velocity is
    its centre's displacement from the nearest person of the previous frame within ``gate_speed``
    m/s (0 when none or with a single frame); ``half_size``: the (low, high) clamp of a person's
    half size, m."""
    now = segment_scan(scan[:, -1], max_range, segment_gap, max_tracks)
    position, half, person = _centres(now, half_size, max_obstacle_width)
    # The previous frame, not the oldest: the robot's velocity observation is the command it
    # drove over the last step only, so only that step's own motion is known exactly.
    span = dt
    moved = torch.zeros_like(position)
    if scan.shape[1] > 1:
        old = segment_scan(scan[:, -2], max_range, segment_gap, max_tracks)
        old_pos, _, old_person = _centres(old, half_size, max_obstacle_width)
        old_pos = past_to_current(old_pos, velocity, span)
        distance = torch.cdist(position, old_pos).masked_fill(~old_person[:, None, :], torch.inf)
        best, match = distance.min(-1)  # [B, S]
        found = person & (best <= gate_speed * span + 0.5 * segment_gap)
        matched = old_pos.gather(1, match[..., None].expand(*match.shape, 2))
        moved = torch.where(found[..., None], position - matched, moved)
    points, hit = scan_points(scan[:, -1], max_range)
    wide = now.present & ~person  # [B, S]
    label = now.label
    static_present = hit & (label >= 0) & wide.gather(1, label.clamp_min(0))
    # Hits beyond the S nearest segments are not tracked: keep them as static points too.
    static_present |= hit & (label < 0)
    slot = torch.where(hit & (label >= 0) & person.gather(1, label.clamp_min(0)), label, -1)
    return Tracks(position, moved / max(span, 1e-6), half, person, points, static_present, slot)
