"""2D LIDAR by exact ray casting against oriented boxes (slab test) and the arena walls.

Beam ``r`` of a sensor at pose (x, y, theta) points along ``theta + beam_angles[r]``. A reading is
the distance (m) to the nearest surface hit, clipped to ``max_range``; a sensor inside a box reads 0.
:func:`corrupt_ranges` is the sensor's noise model (range noise, dropped beams), applied to the
unclipped distances before that clip.
"""

from __future__ import annotations

import math

import torch
from torch import Tensor

# A direction component below this is treated as parallel to that slab: over the 3.5 m range such
# a beam drifts by < 4 micrometres, and the slab test becomes exact and symmetric for it (a beam
# running along a face hits it from either side, as touching counts in the collision test).
_PARALLEL = 1e-6


def beam_angles(n_beams: int, dtype=torch.float32, device=None) -> Tensor:
    """Beam directions relative to the heading: ``2 pi i / n_beams`` for i < n_beams, ``[n_beams]``."""
    return torch.arange(n_beams, dtype=dtype, device=device) * (2 * math.pi / n_beams)


def _slab(o: Tensor, h: Tensor, d: Tensor) -> tuple[Tensor, Tensor]:
    """Entry/exit ray parameters through the slab |x| <= h for origins o and directions d."""
    parallel = d.abs() < _PARALLEL
    inv = 1.0 / torch.where(parallel, torch.ones_like(d), d)
    t1 = (-h - o) * inv
    t2 = (h - o) * inv
    inside = o.abs() <= h + _PARALLEL  # within a micrometre of the face counts as on it
    big = torch.where(inside, math.inf, -math.inf)  # parallel: all of the ray or none of it
    return (
        torch.where(parallel, -big, torch.minimum(t1, t2)),
        torch.where(parallel, big, torch.maximum(t1, t2)),
    )


def ray_box_distance(
    origin: Tensor,
    rel_cos: Tensor,
    rel_sin: Tensor,
    half: Tensor,
    beam_cos: Tensor,
    beam_sin: Tensor,
) -> Tensor:
    """Slab-test distances from sensors to boxes, in each box's frame.

    origin ``[*B, K, J, 2]``: sensor position in box j's frame (m); rel_cos/rel_sin ``[*B, K, J, 1]``:
    cos/sin of (sensor heading - box heading); half ``[*B, K, J, 2]``; beam_cos/sin ``[R]``.
    Returns ``[*B, K, J, R]`` (m, ``inf`` where the beam misses).
    """
    dx = rel_cos * beam_cos - rel_sin * beam_sin
    dy = rel_sin * beam_cos + rel_cos * beam_sin
    tx_in, tx_out = _slab(origin[..., 0:1], half[..., 0:1], dx)
    ty_in, ty_out = _slab(origin[..., 1:2], half[..., 1:2], dy)
    t_near = torch.maximum(tx_in, ty_in)
    t_far = torch.minimum(tx_out, ty_out)
    hit = (t_near <= t_far) & (t_far >= 0)
    return torch.where(hit, t_near.clamp_min(0.0), torch.full_like(t_near, math.inf))


def arena_exit_distance(pose: Tensor, beam_cos: Tensor, beam_sin: Tensor, arena_half: float) -> Tensor:
    """Distance from sensors ``[*B, K, 3]`` inside the square |x|,|y| <= arena_half to its walls
    along each beam -> ``[*B, K, R]`` (m)."""
    c, s = torch.cos(pose[..., 2:3]), torch.sin(pose[..., 2:3])
    dx = c * beam_cos - s * beam_sin
    dy = s * beam_cos + c * beam_sin
    # Exactly parallel to a wall: that wall is never reached (x / 0 = inf for x > 0). A sensor on
    # the wall line it faces reads 0 (touching counts), also along the wall, where 0 / 0 is NaN.
    x, y = pose[..., 0:1], pose[..., 1:2]
    gap_x = torch.copysign(torch.full_like(dx, arena_half), dx) - x
    gap_y = torch.copysign(torch.full_like(dy, arena_half), dy) - y
    tx = torch.where(gap_x == 0, torch.zeros_like(dx), gap_x / dx)
    ty = torch.where(gap_y == 0, torch.zeros_like(dy), gap_y / dy)
    return torch.minimum(tx, ty).clamp_min(0.0)


def lidar_scan(
    pose: Tensor,
    box_center: Tensor,
    box_angle: Tensor,
    box_half: Tensor,
    beam_cos: Tensor,
    beam_sin: Tensor,
    arena_half: float,
    max_range: float,
    box_visible: Tensor | None = None,
) -> Tensor:
    """LIDAR readings ``[*B, K, R]`` (m) of sensors at poses ``[*B, K, 3]``.

    Each sensor k sees its own set of boxes: centres ``[*B, K, J, 2]``, headings ``[*B, K, J]``,
    half extents ``[*B, K, J, 2]`` (J may be 0), except those with ``box_visible [*B, K, J]`` False;
    the arena walls are always seen.
    """
    walls = arena_exit_distance(pose, beam_cos, beam_sin, arena_half)
    if box_center.shape[-2] > 0:
        rel = pose[..., None, :2] - box_center  # sensor relative to box centre, world frame
        c, s = torch.cos(box_angle), torch.sin(box_angle)
        origin = torch.stack((c * rel[..., 0] + s * rel[..., 1], -s * rel[..., 0] + c * rel[..., 1]), dim=-1)
        dtheta = pose[..., None, 2] - box_angle
        boxes = ray_box_distance(
            origin,
            torch.cos(dtheta)[..., None],
            torch.sin(dtheta)[..., None],
            box_half,
            beam_cos,
            beam_sin,
        )
        if box_visible is not None:
            boxes = boxes.masked_fill(~box_visible[..., None], math.inf)
        walls = torch.minimum(walls, boxes.amin(dim=-2))
    return walls.clamp_max(max_range)


def corrupt_ranges(
    ranges: Tensor,
    max_range: float,
    noise_std: float = 0.0,
    dropout: float = 0.0,
    normal: Tensor | None = None,
    uniform: Tensor | None = None,
) -> Tensor:
    """Exact distances ``[*B, K, R]`` (m, unclipped) -> sensor readings ``[*B, K, R]`` in [0, max_range].

    Each beam gets ``noise_std * normal`` (m; ``normal`` standard normal draws, same shape) and, where
    ``uniform < dropout`` (``uniform`` U[0, 1) draws), reads "no return": ``max_range``, the value
    navrl/deploy/preprocess.py gives a real scan's inf/NaN/0 readings, and what the simulator reads
    where nothing is hit. Then the LIDAR's clip to [0, max_range]. Draws may be None when the
    matching parameter is 0 (the draws come from the caller's generator, so that same seed gives
    the same scan).
    """
    if (noise_std > 0 and normal is None) or (dropout > 0 and uniform is None):
        raise ValueError("corrupt_ranges: noise_std > 0 needs `normal` draws, dropout > 0 `uniform` draws")
    out = ranges
    if noise_std > 0:
        out = out + noise_std * normal
    if dropout > 0:
        out = torch.where(uniform < dropout, torch.full_like(out, max_range), out)
    return out.clamp(0.0, max_range)
