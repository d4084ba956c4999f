"""2D LIDAR by exact ray casting against oriented boxes (slab test) and the arena walls.

Beam ``r`` of a sensor at pose (x, y, theta) points along ``theta + beam_angles[r]``. A reading is
the distance (m) to the nearest surface hit, clipped to ``max_range``; a sensor inside a box reads 0.
:func:`corrupt_ranges` is the sensor's noise model (range noise, dropped beams), applied to the
unclipped distances before that clip.

:func:`lidar_scan` tests every beam against every box (dense). With ``cull=True`` it tests, for each
(sensor, box) pair within range, only the beams inside the box's angular interval, and scatters
those hits into the scan with a min: the cost then grows with the boxes in range and the angles they
cover, not with boxes x beams. Both paths run the same slab arithmetic on the beams they test, and
the cull keeps every beam that can hit, so they agree bit for bit in eager mode. The culled test
is ragged: each pair contributes the beams of its own interval, laid end to end as one list of
(pair, beam) lanes, so that one slab test and one scatter cover every pair whatever its width.
``compiled=True`` runs the walls, the pairs' geometry and the lanes' slab test as three
``torch.compile`` kernels (dynamic shapes, compiled once per process); the sines and cosines stay
eager (compiled ones round differently), so the readings are the same bits
(tests/sim/test_lidar_cull.py).
"""

from __future__ import annotations

import math

import torch
from torch import Tensor

# A direction component below this is treated as parallel to that slab: over the 3.5 m range such
# a beam drifts by < 4 micrometres, and the slab test becomes exact and symmetric for it (a beam
# running along a face hits it from either side, as touching counts in the collision test).
_PARALLEL = 1e-6

# The cull widens each box by this (m) before taking its angular interval and range, and a sensor
# within it of a box tests all beams against that box: the slab test's tolerances (_PARALLEL,
# rounding of the box-frame origin, ~1e-5 m in float32 at 15 m) then stay far inside the interval.
_CULL_INFLATE = 1e-2
# Beams added on each side of a pair's interval, for the rounding of the interval's end angles.
_CULL_MARGIN = 1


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
    cos_h, sin_h = torch.cos(pose[..., 2:3]), torch.sin(pose[..., 2:3])
    return wall_distance(pose[..., :2], cos_h, sin_h, beam_cos, beam_sin, arena_half)


def wall_distance(
    xy: Tensor, cos_h: Tensor, sin_h: Tensor, beam_cos: Tensor, beam_sin: Tensor, arena_half: float | Tensor
) -> Tensor:
    """:func:`arena_exit_distance` from positions ``[*B, K, 2]`` (m) and the cos/sin of the
    headings ``[*B, K, 1]`` -> ``[*B, K, R]`` (m); ``arena_half`` (m) a number or a 0-d tensor."""
    dx = cos_h * beam_cos - sin_h * beam_sin
    dy = sin_h * beam_cos + cos_h * beam_sin
    # Exactly parallel to a wall: that wall is never reached (x / 0 = inf for x > 0). A sensor on
    # the wall line it faces reads 0 (touching counts), also along the wall, where 0 / 0 is NaN.
    x, y = xy[..., 0:1], xy[..., 1:2]
    half = torch.as_tensor(arena_half, dtype=dx.dtype, device=dx.device)
    gap_x = torch.copysign(half, dx) - x
    gap_y = torch.copysign(half, dy) - y
    tx = torch.where(gap_x == 0, torch.zeros_like(dx), gap_x / dx)
    ty = torch.where(gap_y == 0, torch.zeros_like(dy), gap_y / dy)
    return torch.minimum(tx, ty).clamp_min(0.0)


def _clipped_walls(
    xy: Tensor,
    cos_h: Tensor,
    sin_h: Tensor,
    beam_cos: Tensor,
    beam_sin: Tensor,
    arena_half: Tensor,
    max_range: Tensor,
) -> Tensor:
    """:func:`wall_distance` clipped to ``max_range`` (m), the compiled walls of the cull; both
    limits 0-d tensors, so that a new arena or range is no new compilation."""
    return wall_distance(xy, cos_h, sin_h, beam_cos, beam_sin, arena_half).clamp_max(max_range)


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
    cull: bool = False,
    compiled: bool = False,
) -> Tensor:
    """LIDAR readings ``[*B, K, R]`` (m) of sensors at poses ``[*B, K, 3]``.

    Each sensor k sees its own set of boxes: centres ``[*B, K, J, 2]``, headings ``[*B, K, J]``,
    half extents ``[*B, K, J, 2]`` (J may be 0), except those with ``box_visible [*B, K, J]`` False;
    the arena walls are always seen. ``cull``: test only the beams that can hit each box in range
    (same readings; needs the evenly spaced beams of :func:`beam_angles`); ``compiled``: the cull's
    walls, pair geometry and slab tests as compiled kernels (same readings; needs a torch.compile
    toolchain).
    """
    if cull:
        scan = _culled_walls(pose, beam_cos, beam_sin, arena_half, max_range, compiled)
        if box_center.shape[-2] > 0:
            _culled_boxes(
                scan,
                pose,
                box_center,
                box_angle,
                box_half,
                beam_cos,
                beam_sin,
                max_range,
                box_visible,
                compiled,
            )
        return scan
    walls = arena_exit_distance(pose, beam_cos, beam_sin, arena_half)
    if box_center.shape[-2] > 0:
        cos_box, sin_box, rel_cos, rel_sin = _box_trig(pose[..., None, 2], box_angle)
        origin = _box_origin(pose[..., None, :2], box_center, cos_box, sin_box)
        boxes = ray_box_distance(origin, rel_cos[..., None], rel_sin[..., None], box_half, beam_cos, beam_sin)
        if box_visible is not None:
            boxes = boxes.masked_fill(~box_visible[..., None], math.inf)
        walls = torch.minimum(walls, boxes.amin(dim=-2))
    return walls.clamp_max(max_range)


def _box_trig(theta: Tensor, angle: Tensor) -> tuple[Tensor, Tensor, Tensor, Tensor]:
    """cos/sin of the box headings ``angle`` and of (sensor heading ``theta`` - box heading), each
    of the broadcast shape (rad in, unitless out). One function for both LIDAR paths, so that they
    compute the very same numbers; the cull calls it eagerly (a compiled sine rounds differently)."""
    dtheta = theta - angle
    return torch.cos(angle), torch.sin(angle), torch.cos(dtheta), torch.sin(dtheta)


def _box_origin(xy: Tensor, center: Tensor, cos_box: Tensor, sin_box: Tensor) -> Tensor:
    """Sensor positions ``[..., 2]`` (m) in the frames of boxes at ``center [..., 2]`` with heading
    cos/sin ``[...]``: the sensor relative to the box centre, rotated by minus the box heading."""
    rel = xy - center
    x, y = rel[..., 0], rel[..., 1]
    return torch.stack((cos_box * x + sin_box * y, -sin_box * x + cos_box * y), dim=-1)


# Its shapes depend on the data (how many pairs are in range): under torch.compile it runs eagerly
# between compiled graphs rather than recompiling for every new count.
@torch.compiler.disable
def _culled_walls(
    pose: Tensor,
    beam_cos: Tensor,
    beam_sin: Tensor,
    arena_half: float,
    max_range: float,
    compiled: bool = False,
) -> Tensor:
    """The walls' readings ``[*B, K, R]`` clipped to ``max_range`` (m), a new contiguous buffer
    the cull's boxes are min-ed into (so no clip follows). Eager: :func:`arena_exit_distance` for
    sensors within ``max_range`` of a wall, ``max_range`` for the others (every wall lies beyond it
    on every beam, so the clip would give that); ``compiled``: every sensor in one kernel."""
    if compiled:
        cos_h, sin_h = torch.cos(pose[..., 2:3]), torch.sin(pose[..., 2:3])
        limits = pose.new_tensor(arena_half), pose.new_tensor(max_range)
        return _compiled(_clipped_walls)(pose[..., :2], cos_h, sin_h, beam_cos, beam_sin, *limits)
    gap = arena_half - pose[..., :2].abs().amax(-1)  # distance to the nearest wall line, m
    near = (gap <= max_range + _CULL_INFLATE).reshape(-1).nonzero().squeeze(-1)
    flat = pose.reshape(-1, 3)[near]
    scan = pose.new_full((pose[..., 0].numel(), beam_cos.shape[0]), max_range)
    scan[near] = arena_exit_distance(flat, beam_cos, beam_sin, arena_half).clamp_max(max_range)
    return scan.reshape(*pose.shape[:-1], beam_cos.shape[0])


def beam_interval(
    origin: Tensor, rel_cos: Tensor, rel_sin: Tensor, half: Tensor, n_beams: int
) -> tuple[Tensor, Tensor]:
    """First beam (long, in [0, R)) and beam count (long) that cover box j seen from a sensor.

    origin ``[P, 2]`` (sensor in the box frame, m), rel_cos/rel_sin ``[P, 1]`` (sensor heading - box
    heading), half ``[P, 2]`` (m). A sensor within ``_CULL_INFLATE`` of the box gets count ``R``.
    """
    h = half + _CULL_INFLATE
    # Which side of each slab the sensor lies on (-1, 0 within it, +1), and the two corners on the
    # box's silhouette from there: the near face's ends when the sensor lies within one slab, the
    # two corners off the diagonal when within neither (a sensor within both is near: all beams).
    side = torch.where(origin > h, 1.0, torch.where(origin < -h, -1.0, 0.0))
    sx, sy, hx, hy = side[:, 0], side[:, 1], h[:, 0], h[:, 1]
    ax = torch.where(sx == 0, -hx, torch.where(sy == 0, sx * hx, -sx * hx)) - origin[:, 0]
    ay = torch.where(sy == 0, -hy, sy * hy) - origin[:, 1]
    bx = torch.where(sx == 0, hx, sx * hx) - origin[:, 0]
    by = torch.where(sy == 0, hy, torch.where(sx == 0, sy * hy, -sy * hy)) - origin[:, 1]
    # Signed angle from corner a to corner b as seen from the sensor (below pi from outside a convex
    # box), and the bearing of the interval's first edge in the sensor's frame.
    extent = torch.atan2(ax * by - ay * bx, ax * bx + ay * by)
    ex, ey = torch.where(extent >= 0, ax, bx), torch.where(extent >= 0, ay, by)
    c, s = rel_cos[:, 0], rel_sin[:, 0]
    per_rad = n_beams / (2 * math.pi)
    # Beam r points at 2 pi r / R from the sensor's heading.
    u_lo = torch.atan2(c * ey - s * ex, c * ex + s * ey) * per_rad
    u_hi = u_lo + extent.abs() * per_rad
    first = torch.floor(u_lo).long() - _CULL_MARGIN
    count = torch.floor(u_hi).long() - first + 1 + _CULL_MARGIN
    near = (origin.abs() <= h).all(-1)
    count = torch.where(near, n_beams, count.clamp_max(n_beams))
    return torch.remainder(first, n_beams), count


# Its shapes depend on the data (how many pairs are in range): under torch.compile it runs eagerly
# between compiled graphs rather than recompiling for every new count.
@torch.compiler.disable
def _culled_boxes(
    scan: Tensor,
    pose: Tensor,
    center: Tensor,
    angle: Tensor,
    half: Tensor,
    beam_cos: Tensor,
    beam_sin: Tensor,
    max_range: float,
    visible: Tensor | None,
    compiled: bool = False,
) -> None:
    """Mins the boxes ``[*B, K, J, ...]`` of :func:`lidar_scan` into ``scan [*B, K, R]`` (m, in
    place, contiguous), testing only the beams in each in-range (sensor, box) pair's interval."""
    n_beams = scan.shape[-1]
    # In range: some point of the (inflated) box lies within max_range of the sensor.
    gap = pose[..., None, :2] - center
    reach = max_range + (half * half).sum(-1).sqrt() + _CULL_INFLATE
    keep = (gap * gap).sum(-1) <= reach * reach
    if visible is not None:
        keep &= visible
    pair = keep.reshape(-1).nonzero().squeeze(-1)  # [P] flat (sensor, box) indices
    if pair.numel() == 0:
        return
    trig = torch.stack(_box_trig(pose[..., None, 2], angle), -1)  # [*B, K, J, 4]
    geometry, lanes = (
        (_compiled(pair_geometry), _compiled(lane_hits)) if compiled else (pair_geometry, lane_hits)
    )
    slab, base, first, count = geometry(pose, center, half, trig, pair, n_beams)
    # The lanes: pair p's beams first[p] .. first[p] + count[p] - 1 (mod R), every pair's end to
    # end; lane i (of all) belongs to pair p from lane_start[p] on and tests beam i + first[p] -
    # lane_start[p].
    lane_start = torch.cumsum(count, 0) - count
    pair_of_lane = torch.repeat_interleave(
        torch.arange(count.shape[0], device=count.device), count, output_size=int(count.sum())
    )
    index, dist = lanes(slab, torch.stack((base, first - lane_start), -1), pair_of_lane, beam_cos, beam_sin)
    scan.view(-1).scatter_reduce_(0, index, dist, "amin")


def pair_geometry(
    pose: Tensor, center: Tensor, half: Tensor, trig: Tensor, pair: Tensor, n_beams: int
) -> tuple[Tensor, Tensor, Tensor, Tensor]:
    """The culled pairs' slab-test inputs and beam intervals.

    pose ``[*B, K, 3]``, boxes ``center``/``half`` ``[*B, K, J, 2]`` (m), ``trig [*B, K, J, 4]``
    (:func:`_box_trig`'s four, stacked), ``pair [P]`` (long, flat (sensor, box) indices) ->
    ``slab [P, 6]``: the sensor in the box frame (m), cos/sin of (sensor - box heading) and the
    box's half extents (m), as :func:`beam_interval` takes them; the flat scan index of each pair's
    beam 0 ``[P]`` and :func:`beam_interval`'s first beam and count ``[P]`` (long).
    """
    n_boxes = center.shape[-2]
    row = pair // n_boxes  # the sensor of each pair
    trig, half = trig.reshape(-1, 4).index_select(0, pair), half.reshape(-1, 2).index_select(0, pair)
    xy, center = pose.reshape(-1, 3)[:, :2].index_select(0, row), center.reshape(-1, 2).index_select(0, pair)
    origin = _box_origin(xy, center, trig[:, 0], trig[:, 1])
    first, count = beam_interval(origin, trig[:, 2:3], trig[:, 3:4], half, n_beams)
    return torch.cat((origin, trig[:, 2:], half), -1), row * n_beams, first, count


def lane_hits(
    slab: Tensor, start: Tensor, pair_of_lane: Tensor, beam_cos: Tensor, beam_sin: Tensor
) -> tuple[Tensor, Tensor]:
    """The cull's slab test on its L lanes: ``slab [P, 6]`` as :func:`pair_geometry` returns it,
    ``start [P, 2]`` (long: the flat scan index of the pair's beam 0, and its first beam minus its
    first lane), each lane's pair ``pair_of_lane [L]`` (long) -> flat scan indices ``[L]`` (long)
    and distances ``[L]`` (m, inf where the beam misses). Lane i tests beam (i + start[p, 1]) mod R
    of its pair p."""
    # index_select rather than indexing: eagerly ~3x faster on these row gathers.
    slab, start = slab.index_select(0, pair_of_lane), start.index_select(0, pair_of_lane)
    lane = torch.arange(pair_of_lane.shape[0], device=pair_of_lane.device)
    beam = torch.remainder(lane + start[:, 1], beam_cos.shape[0])
    beam_cos, beam_sin = beam_cos.index_select(0, beam)[:, None], beam_sin.index_select(0, beam)[:, None]
    dist = ray_box_distance(slab[:, 0:2], slab[:, 2:3], slab[:, 3:4], slab[:, 4:6], beam_cos, beam_sin)
    return start[:, 0] + beam, dist[:, 0]


_COMPILED: dict[object, object] = {}


def _compiled(fn):
    """``fn`` compiled once per process, shape-generic (pair and lane counts vary every scan)."""
    if fn not in _COMPILED:
        _COMPILED[fn] = torch.compile(fn, dynamic=True)
    return _COMPILED[fn]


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
