"""Layouts: where agents start and where navigators' goals are, sampled for a whole batch at once.

Every sampler returns ``pose [B, N, 3]`` (navigators first) and ``goal [B, K, 2]`` for all rows; the
caller keeps the rows it resets. Rows whose sample breaks a spacing rule are redrawn (a bounded loop
over tries, never over rows) so that no start overlaps another agent, a wall or an obstacle.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import torch
from torch import Tensor

from navrl.sim.geometry import boxes_outside_arena, boxes_overlap, square_half, wrap_angle
from navrl.sim.rows import for_any_rows

CHASING, BLOCKING, CROSSING = 0, 1, 2
SWAP6_STARTS = ((7.73, -2.07), (8.0, 0.0), (7.73, 2.07), (-7.73, 2.07), (-8.0, 0.0), (-7.73, -2.07))


class LayoutError(RuntimeError):
    """No valid placement was found (the spacing rules cannot be met in the space given)."""


@dataclass(frozen=True)
class Obstacles:
    """Static boxes: centres ``[O, 2]`` (m), headings ``[O]`` (rad), half extents ``[O, 2]`` (m)."""

    center: Tensor
    angle: Tensor
    half: Tensor

    @property
    def count(self) -> int:
        """Number of boxes O."""
        return self.center.shape[0]

    @staticmethod
    def empty(dtype=torch.float32, device=None) -> Obstacles:
        """No obstacles."""
        z = torch.zeros(0, 2, dtype=dtype, device=device)
        return Obstacles(z, torch.zeros(0, dtype=dtype, device=device), z.clone())


@dataclass(frozen=True)
class Arena:
    """The walled square |x|, |y| <= half (m) and its static boxes."""

    half: float
    obstacles: Obstacles


def _facing(src: Tensor, dst: Tensor) -> Tensor:
    """Heading (rad) from points ``src [..., 2]`` towards ``dst [..., 2]``."""
    d = dst - src
    return torch.atan2(d[..., 1], d[..., 0])


def _toward_room(start: Tensor, dist: Tensor, bearing: Tensor, room: float) -> Tensor:
    """Flips a bearing (rad) by pi where the goal it gives would leave the square |x|,|y| <= room.

    Near a wall this favours directions into the room (a feasible direction whose opposite is not
    gets twice the mass); in the open it changes nothing. It cuts the redraws of rows near walls.
    """
    ahead = start + dist[..., None] * torch.stack((torch.cos(bearing), torch.sin(bearing)), -1)
    outside = (ahead.abs() > room).any(-1)
    return torch.where(outside, bearing + math.pi, bearing)


def placement_violations(
    pose: Tensor,
    half_size: Tensor,
    goal: Tensor,
    arena: Arena,
    min_spacing: float,
    goal_margin: float,
) -> Tensor:
    """True for rows ``[B]`` whose starts overlap (with ``min_spacing`` clearance) each other, the
    walls or an obstacle, or whose goals lie within ``goal_margin`` of a wall or inside an obstacle.

    Agents are spaced by their circumscribed circles, so the rule holds for any heading.
    """
    xy = pose[..., :2]
    radius = half_size * math.sqrt(2.0)
    dist = torch.cdist(xy, xy)
    need = radius.unsqueeze(-1) + radius.unsqueeze(-2) + min_spacing
    n = xy.shape[-2]
    eye = torch.eye(n, dtype=torch.bool, device=xy.device)
    bad = ((dist < need) & ~eye).flatten(-2).any(-1)
    grown = square_half(half_size + min_spacing)
    bad |= boxes_outside_arena(xy, pose[..., 2], grown, arena.half).any(-1)
    bad |= (goal.abs() > arena.half - goal_margin).flatten(-2).any(-1)
    obs = arena.obstacles
    if obs.count:
        b = xy.shape[0]
        oc = obs.center.expand(b, -1, -1)
        oa = obs.angle.expand(b, -1)
        oh = obs.half.expand(b, -1, -1)
        bad |= boxes_overlap(xy, pose[..., 2], grown, oc, oa, oh).flatten(-2).any(-1)
        gz = torch.zeros_like(goal[..., 0])
        gh = torch.full_like(goal, goal_margin)
        bad |= boxes_overlap(goal, gz, gh, oc, oa, oh).flatten(-2).any(-1)
    return bad


def resample_until_valid(
    place: Callable[[Tensor], tuple[Tensor, Tensor, Tensor]],
    mask: Tensor,
    candidates: int = 4,
    max_rounds: int = 50,
) -> tuple[Tensor, Tensor]:
    """Draws ``(pose, goal)`` for every row ``[B]``, then redraws the masked rows that break a rule.

    ``place(idx)`` draws for rows ``idx [n]`` and flags the bad draws: ``(pose, goal, bad [n])``.
    Each redraw round tries ``candidates`` draws per pending row at once and keeps the first good one,
    so a few rounds suffice even when a single draw often fails. Unmasked rows keep the first draw.
    """
    rows = torch.arange(mask.shape[0], device=mask.device)
    pose, goal, bad = place(rows)
    pending = rows[bad & mask]
    for _ in range(max_rounds):
        if pending.numel() == 0:
            return pose, goal
        p = pending.numel()
        idx = pending.repeat(candidates)  # candidate c of pending row i sits at c * p + i
        new_pose, new_goal, new_bad = place(idx)
        ok = ~new_bad.view(candidates, p)
        found = ok.any(0)
        pick = ok.to(torch.int8).argmax(0) * p + torch.arange(p, device=mask.device)
        pose = pose.index_put((pending[found],), new_pose[pick[found]])
        goal = goal.index_put((pending[found],), new_goal[pick[found]])
        pending = pending[~found]
    if pending.numel():
        raise LayoutError(
            f"could not place agents without overlap in {pending.numel()} rows after "
            f"{max_rounds} x {candidates} tries: reduce scenario.min_spacing or the agent sizes, "
            "or enlarge env.arena.size"
        )
    return pose, goal


def _scaled(u: Tensor, low: float, high: float) -> Tensor:
    """U[0, 1) draws -> U[low, high)."""
    return low + (high - low) * u


def _split_draws(u: Tensor, b: int, shapes: tuple[tuple[int, ...], ...]) -> list[Tensor]:
    """One flat run of U[0, 1) draws ``[b * sum(sizes)]`` -> one tensor ``[b, *shape]`` per shape, in
    order. On CPU the generator fills a tensor element by element, so these are the values that
    one ``torch.rand((b, *shape))`` call per shape, in the same order, would give (on CUDA another,
    equally uniform, stream)."""
    sizes = [b * math.prod(shape) for shape in shapes]
    return [part.view(b, *shape) for part, shape in zip(torch.split(u, sizes), shapes)]


@dataclass(frozen=True)
class AdversarialLayout:
    """Parameters of the chasing / blocking / crossing starts (m, rad)."""

    goal_distance: tuple[float, float] = (4.0, 5.5)
    chase_radius: tuple[float, float] = (1.0, 2.0)
    block_radius: tuple[float, float] = (1.0, 2.0)
    block_spread: float = math.pi / 2
    cross_fraction: float = 0.75
    cross_spread: float = 3.0
    wall_margin: float = 1.0
    min_spacing: float = 0.3


def sample_adversarial(
    gen: torch.Generator,
    paradigm: Tensor,
    half_size: Tensor,
    arena: Arena,
    params: AdversarialLayout,
    mask: Tensor,
    compiled: bool = False,
) -> tuple[Tensor, Tensor]:
    """Protagonist (agent 0) + M adversaries per row ``[B]``, placed by each row's paradigm.

    Chasing: adversaries on a ring of radius ``chase_radius`` around the protagonist, evenly spread.
    Blocking: adversaries ``block_radius`` from the goal, within ``block_spread`` of the goal->start
    direction (between the protagonist and its goal region). Crossing: adversaries on a line across
    the path at ``cross_fraction`` of the way, so the goal lies behind them. Adversaries face the
    protagonist; the protagonist's heading is uniform. Returns pose ``[B, 1+M, 3]``, goal ``[B, 1, 2]``.
    ``compiled``: the placement arithmetic and its checks run as one compiled kernel per draw (the
    same draws from ``gen``; the floats may differ from the eager ones in the last bits).
    """
    m = half_size.shape[1] - 1
    like = half_size
    obs = arena.obstacles
    place_fn = for_any_rows(_adversarial_place) if compiled else _adversarial_place
    shapes = ((2,), (), (), (), (m,), (1,), (m,), (m,), (m,), (m,))

    def place(idx: Tensor) -> tuple[Tensor, Tensor, Tensor]:
        b = idx.shape[0]
        u = torch.rand(b * (6 + 5 * m), generator=gen, dtype=like.dtype, device=like.device)
        rows = (_split_draws(u, b, shapes), paradigm[idx], half_size[idx])
        return place_fn(rows, arena.half, obs.center, obs.angle, obs.half, params)

    try:
        return resample_until_valid(place, mask)
    except LayoutError as err:
        raise LayoutError(
            f"{m} adversaries of side up to {2 * float(half_size[:, 1:].max()):.2f} m do not fit the"
            f" chasing ring (scenario.chase_radius={list(params.chase_radius)}), the blocking arc"
            f" (scenario.block_radius={list(params.block_radius)}, block_spread={params.block_spread:g})"
            f" or the crossing line (scenario.cross_spread={params.cross_spread:g}) with"
            f" scenario.min_spacing={params.min_spacing:g}: lower scenario.n_adversaries or widen that"
            f" region ({err})"
        ) from err


def _adversarial_place(
    rows: tuple[list[Tensor], Tensor, Tensor],
    arena_half: float,
    obstacle_center: Tensor,
    obstacle_angle: Tensor,
    obstacle_half: Tensor,
    params: AdversarialLayout,
) -> tuple[Tensor, Tensor, Tensor]:
    """:func:`sample_adversarial`'s draw of ``b`` rows: ``rows`` = (the U[0, 1) draws, each row's
    ``paradigm [b]``, ``half_size [b, 1+M]``) -> (pose, goal, bad [b])."""
    draws, paradigm, half_size = rows
    m = half_size.shape[1] - 1
    like = half_size
    arena = Arena(arena_half, Obstacles(obstacle_center, obstacle_angle, obstacle_half))
    room = arena_half - params.wall_margin
    spread_idx = torch.arange(m, dtype=like.dtype, device=like.device)
    start, heading, dist, bearing, ring_r, ring_a, frac, arc_r, jitter, along = draws
    start = _scaled(start, -room, room)
    heading = _scaled(heading, -math.pi, math.pi)
    dist = _scaled(dist, *params.goal_distance)
    bearing = _toward_room(start, dist, _scaled(bearing, -math.pi, math.pi), room)
    path_dir = torch.stack((torch.cos(bearing), torch.sin(bearing)), -1)
    goal = start + dist[:, None] * path_dir
    # Chasing ring.
    ring_r = _scaled(ring_r, *params.chase_radius)
    ring_a = _scaled(ring_a, -math.pi, math.pi) + 2 * math.pi * spread_idx / m
    chase = start[:, None] + ring_r[..., None] * torch.stack((torch.cos(ring_a), torch.sin(ring_a)), -1)
    # Blocking arc around the goal, facing the start.
    back = bearing[:, None] + math.pi
    frac = (spread_idx + _scaled(frac, 0.0, 1.0)) / m  # stratified in [0, 1)
    arc = back + params.block_spread * (2 * frac - 1)
    arc_r = _scaled(arc_r, *params.block_radius)
    block = goal[:, None] + arc_r[..., None] * torch.stack((torch.cos(arc), torch.sin(arc)), -1)
    # Crossing line across the path, goal behind it.
    normal = torch.stack((-path_dir[:, 1], path_dir[:, 0]), -1)
    offsets = (
        torch.linspace(-1.0, 1.0, m, dtype=like.dtype, device=like.device)
        if m > 1
        else (torch.zeros(1, dtype=like.dtype, device=like.device))
    )
    lateral = params.cross_spread * (offsets + _scaled(jitter, -0.15, 0.15))
    along = dist[:, None] * params.cross_fraction + _scaled(along, -0.25, 0.25)
    cross = start[:, None] + along[..., None] * path_dir[:, None] + lateral[..., None] * normal[:, None]
    p = paradigm[:, None, None]
    adv = torch.where(p == CHASING, chase, torch.where(p == BLOCKING, block, cross))
    adv_heading = _facing(adv, start[:, None])
    pose = torch.cat(
        (
            torch.cat((start, heading[:, None]), -1)[:, None],
            torch.cat((adv, adv_heading[..., None]), -1),
        ),
        dim=1,
    )
    goal = goal[:, None]
    bad = placement_violations(pose, half_size, goal, arena, params.min_spacing, params.wall_margin)
    return pose, goal, bad


def swap6(half_size: Tensor) -> tuple[Tensor, Tensor]:
    """The authors' 6-robot swap: starts on a radius-8 circle, each goal the antipodal start.
    half_size ``[B, 6]`` -> pose ``[B, 6, 3]`` facing the goals, goal ``[B, 6, 2]``."""
    b = half_size.shape[0]
    start = torch.tensor(SWAP6_STARTS, dtype=half_size.dtype, device=half_size.device)
    goal = -start
    heading = _facing(start, goal)
    pose = torch.cat((start, heading[:, None]), -1)
    return pose.expand(b, -1, -1).clone(), goal.expand(b, -1, -1).clone()


def circle(half_size: Tensor, radius: float) -> tuple[Tensor, Tensor]:
    """N robots evenly on a circle of ``radius`` m, goal diametrically opposite, facing the centre.
    half_size ``[B, N]`` -> pose ``[B, N, 3]``, goal ``[B, N, 2]``."""
    b, n = half_size.shape
    a = torch.arange(n, dtype=half_size.dtype, device=half_size.device) * (2 * math.pi / n)
    start = radius * torch.stack((torch.cos(a), torch.sin(a)), -1)
    pose = torch.cat((start, wrap_angle(a + math.pi)[:, None]), -1)
    pose = pose.expand(b, -1, -1).clone()
    if n >= 2:
        # Neighbours on the circle are the closest pairs: none of them may start overlapping.
        nxt = pose.roll(-1, dims=1)
        box, box_next = square_half(half_size), square_half(half_size.roll(-1, dims=1))
        hit = boxes_overlap(
            pose[..., None, :2],
            pose[..., None, 2],
            box[..., None, :],
            nxt[..., None, :2],
            nxt[..., None, 2],
            box_next[..., None, :],
        )
        if bool(hit.any()):
            raise LayoutError(
                f"a circle of radius {radius} m cannot hold {n} robots of side "
                f"{2 * float(half_size.max()):.2f} m without overlapping starts: raise"
                " scenario.circle_radius or lower scenario.n_navigators"
            )
    return pose, (-start).expand(b, -1, -1).clone()


def sample_random(
    gen: torch.Generator,
    half_size: Tensor,
    arena: Arena,
    goal_distance: tuple[float, float],
    wall_margin: float,
    min_spacing: float,
    mask: Tensor,
    compiled: bool = False,
) -> tuple[Tensor, Tensor]:
    """N robots with uniform starts and headings, each goal ``goal_distance`` m from its start;
    starts and goals are each ``min_spacing`` apart. -> pose ``[B, N, 3]``, goal ``[B, N, 2]``.
    ``compiled``: as in :func:`sample_adversarial`."""
    n = half_size.shape[1]
    like = half_size
    obs = arena.obstacles
    place_fn = for_any_rows(_random_place) if compiled else _random_place
    spacing = (tuple(goal_distance), wall_margin, min_spacing)
    shapes = ((n, 2), (n, 1), (n, 1), (n,))

    def place(idx: Tensor) -> tuple[Tensor, Tensor, Tensor]:
        b = idx.shape[0]
        u = torch.rand(b * n * 5, generator=gen, dtype=like.dtype, device=like.device)
        rows = (_split_draws(u, b, shapes), half_size[idx])
        return place_fn(rows, arena.half, obs.center, obs.angle, obs.half, *spacing)

    return resample_until_valid(place, mask)


def sample_ring(
    gen: torch.Generator,
    half_size: Tensor,
    arena: Arena,
    radius: tuple[float, float],
    wall_margin: float,
    min_spacing: float,
    mask: Tensor,
    jitter: float,
) -> tuple[Tensor, Tensor]:
    """N robots on a ring of radius U[``radius``] m about a random centre, each goal the antipodal
    point, all facing the centre: the circle layout with its radius, centre, rotation and spacing
    drawn per row (each start moves by up to ``jitter`` of half the even spacing, so no two
    bunch), so every pair still meets near the middle. -> pose ``[B, N, 3]``, goal ``[B, N, 2]``."""
    n = half_size.shape[1]
    like = half_size
    room = arena.half - wall_margin
    shapes = ((1,), (2,), (1,), (n,))

    def place(idx: Tensor) -> tuple[Tensor, Tensor, Tensor]:
        b = idx.shape[0]
        u = torch.rand(b * (n + 4), generator=gen, dtype=like.dtype, device=like.device)
        r, centre, turn, wobble = _split_draws(u, b, shapes)
        r = _scaled(r, *radius)
        centre = _scaled(centre, -1.0, 1.0) * (room - r).clamp_min(0.0)
        step = 2 * math.pi / n
        angle = (
            torch.arange(n, dtype=like.dtype, device=like.device) * step
            + _scaled(turn, 0.0, step)
            + _scaled(wobble, -0.5, 0.5) * (jitter * step)
        )
        offset = r[..., None] * torch.stack((torch.cos(angle), torch.sin(angle)), -1)
        start, goal = centre[:, None] + offset, centre[:, None] - offset
        pose = torch.cat((start, wrap_angle(angle + math.pi)[..., None]), -1)
        bad = placement_violations(pose, half_size[idx], goal, arena, min_spacing, wall_margin)
        return pose, goal, bad

    return resample_until_valid(place, mask)


def _random_place(
    rows: tuple[list[Tensor], Tensor],
    arena_half: float,
    obstacle_center: Tensor,
    obstacle_angle: Tensor,
    obstacle_half: Tensor,
    goal_distance: tuple[float, float],
    wall_margin: float,
    min_spacing: float,
) -> tuple[Tensor, Tensor, Tensor]:
    """:func:`sample_random`'s draw of ``b`` rows: ``rows`` = (the U[0, 1) draws, each row's
    ``half_size [b, N]``) -> (pose, goal, bad [b])."""
    draws, half_size = rows
    n = half_size.shape[1]
    like = half_size
    arena = Arena(arena_half, Obstacles(obstacle_center, obstacle_angle, obstacle_half))
    room = arena_half - wall_margin
    start, heading, dist, bearing = draws
    start = _scaled(start, -room, room)
    heading = _scaled(heading, -math.pi, math.pi)
    dist = _scaled(dist, *goal_distance)
    bearing = _toward_room(start, dist[..., 0], _scaled(bearing, -math.pi, math.pi), room)
    goal = start + dist * torch.stack((torch.cos(bearing), torch.sin(bearing)), -1)
    pose = torch.cat((start, heading), -1)
    bad = placement_violations(pose, half_size, goal, arena, min_spacing, wall_margin)
    gd = torch.cdist(goal, goal) + torch.eye(n, dtype=like.dtype, device=like.device) * 1e9
    bad = bad | (gd < min_spacing + 2 * half_size.amax(-1)[:, None, None]).flatten(1).any(-1)
    return pose, goal, bad
