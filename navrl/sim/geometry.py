"""Planar geometry on batched tensors: angles, frames, oriented boxes (footprints and obstacles).

Frames: world x right, y up; headings counter-clockwise from +x (rad). A box is a centre ``[..., 2]``
(m), a heading ``[...]`` (rad) and half extents ``[..., 2]`` (m) along its own x and y axes.
"""

from __future__ import annotations

import math

import torch
from torch import Tensor


def wrap_angle(angle: Tensor) -> Tensor:
    """Wraps angles (rad, any shape) into (-pi, pi]."""
    wrapped = torch.remainder(angle + math.pi, 2 * math.pi) - math.pi
    return torch.where(wrapped <= -math.pi, wrapped + 2 * math.pi, wrapped)


def to_local_frame(points: Tensor, pose: Tensor) -> Tensor:
    """Expresses world points ``[*B, P, 2]`` in the frames of poses ``[*B, 3]`` -> ``[*B, P, 2]``."""
    c = torch.cos(pose[..., 2]).unsqueeze(-1)
    s = torch.sin(pose[..., 2]).unsqueeze(-1)
    dx = points[..., 0] - pose[..., None, 0]
    dy = points[..., 1] - pose[..., None, 1]
    return torch.stack((c * dx + s * dy, -s * dx + c * dy), dim=-1)


def polar(local: Tensor) -> Tensor:
    """(distance m, bearing rad in (-pi, pi]) of local-frame vectors ``[..., 2]`` -> ``[..., 2]``."""
    dist = torch.linalg.vector_norm(local, dim=-1)
    bearing = wrap_angle(torch.atan2(local[..., 1], local[..., 0]))
    return torch.stack((dist, bearing), dim=-1)


def box_corners(center: Tensor, angle: Tensor, half: Tensor) -> Tensor:
    """Corners of oriented boxes, counter-clockwise from (+hx, +hy): ``[..., 4, 2]`` (m)."""
    signs = torch.tensor(
        [[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]],
        dtype=center.dtype,
        device=center.device,
    )
    local = half.unsqueeze(-2) * signs  # [..., 4, 2]
    c = torch.cos(angle)[..., None]
    s = torch.sin(angle)[..., None]
    x = c * local[..., 0] - s * local[..., 1] + center[..., None, 0]
    y = s * local[..., 0] + c * local[..., 1] + center[..., None, 1]
    return torch.stack((x, y), dim=-1)


def boxes_overlap(
    center_a: Tensor,
    angle_a: Tensor,
    half_a: Tensor,
    center_b: Tensor,
    angle_b: Tensor,
    half_b: Tensor,
) -> Tensor:
    """Separating-axis test for every pair: boxes ``[*B, NA]`` vs ``[*B, NB]`` -> bool ``[*B, NA, NB]``.

    Touching boxes count as overlapping (a contact is a collision).
    """
    d = center_b.unsqueeze(-3) - center_a.unsqueeze(-2)  # [*B, NA, NB, 2]
    ca, sa = torch.cos(angle_a).unsqueeze(-1), torch.sin(angle_a).unsqueeze(-1)  # [*B, NA, 1]
    cb, sb = torch.cos(angle_b).unsqueeze(-2), torch.sin(angle_b).unsqueeze(-2)  # [*B, 1, NB]
    hax, hay = half_a[..., 0].unsqueeze(-1), half_a[..., 1].unsqueeze(-1)
    hbx, hby = half_b[..., 0].unsqueeze(-2), half_b[..., 1].unsqueeze(-2)
    # Rotation of B's axes in A's frame: r[p][q] = axis_p(A) . axis_q(B).
    r00 = (ca * cb + sa * sb).abs()
    r01 = (-ca * sb + sa * cb).abs()
    r10 = (-sa * cb + ca * sb).abs()
    r11 = (sa * sb + ca * cb).abs()
    dx, dy = d[..., 0], d[..., 1]
    # Centre offset projected on A's axes and on B's axes.
    da0 = (dx * ca + dy * sa).abs()
    da1 = (-dx * sa + dy * ca).abs()
    db0 = (dx * cb + dy * sb).abs()
    db1 = (-dx * sb + dy * cb).abs()
    separated = (
        (da0 > hax + hbx * r00 + hby * r01)
        | (da1 > hay + hbx * r10 + hby * r11)
        | (db0 > hax * r00 + hay * r10 + hbx)
        | (db1 > hax * r01 + hay * r11 + hby)
    )
    return ~separated


def boxes_outside_arena(center: Tensor, angle: Tensor, half: Tensor, arena_half: float) -> Tensor:
    """True where a box ``[*B, N]`` touches or crosses the walls of the square |x|,|y| <= arena_half."""
    c, s = torch.cos(angle).abs(), torch.sin(angle).abs()
    reach_x = half[..., 0] * c + half[..., 1] * s
    reach_y = half[..., 0] * s + half[..., 1] * c
    return (center[..., 0].abs() + reach_x >= arena_half) | (center[..., 1].abs() + reach_y >= arena_half)


def square_half(half_size: Tensor) -> Tensor:
    """Half extents ``[..., 2]`` of squares with half side ``half_size [...]`` (m)."""
    return half_size.unsqueeze(-1).expand(*half_size.shape, 2)
