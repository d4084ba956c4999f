"""Layouts: adversarial (chasing / blocking / crossing), swap6, circle and random starts."""

from __future__ import annotations

import math

import pytest
import torch

from navrl.sim.geometry import boxes_outside_arena, boxes_overlap, square_half, wrap_angle
from navrl.sim.layouts import (
    BLOCKING,
    CHASING,
    CROSSING,
    AdversarialLayout,
    Arena,
    LayoutError,
    Obstacles,
    circle,
    placement_violations,
    sample_adversarial,
    sample_random,
    sample_ring,
    swap6,
)

PI = math.pi
B = 256
N = 4  # protagonist + 3 adversaries
EPS = 1e-5  # float32 slack on range checks


def arena(half: float = 10.0, obstacles: Obstacles | None = None) -> Arena:
    return Arena(half, Obstacles.empty() if obstacles is None else obstacles)


def sizes(seed: int, b: int = B, n: int = N) -> torch.Tensor:
    gen = torch.Generator().manual_seed(seed)
    return torch.rand(b, n, generator=gen) * 0.2 + 0.1  # half sides in [0.1, 0.3] m


def adversarial(paradigm, seed=0, half_size=None, ar=None, params=None, mask=None):
    half_size = sizes(seed) if half_size is None else half_size
    b = half_size.shape[0]
    if isinstance(paradigm, int):
        paradigm = torch.full((b,), paradigm, dtype=torch.long)
    mask = torch.ones(b, dtype=torch.bool) if mask is None else mask
    gen = torch.Generator().manual_seed(seed)
    pose, goal = sample_adversarial(
        gen, paradigm, half_size, ar or arena(), params or AdversarialLayout(), mask
    )
    return pose, goal, half_size


def assert_no_overlap(pose, half_size, rows=None):
    xy, th, h = pose[..., :2], pose[..., 2], square_half(half_size)
    pair = boxes_overlap(xy, th, h, xy, th, h)
    pair &= ~torch.eye(pose.shape[1], dtype=torch.bool)
    if rows is not None:
        pair = pair[rows]
    assert not bool(pair.any()), f"{int(pair.any(-1).any(-1).sum())} rows with overlapping starts"


def assert_inside(pose, half_size, arena_half, rows=None):
    out = boxes_outside_arena(pose[..., :2], pose[..., 2], square_half(half_size), arena_half)
    if rows is not None:
        out = out[rows]
    assert not bool(out.any())


# -------------------------------------------------------------------------------- sample_adversarial


@pytest.mark.parametrize("paradigm", [CHASING, BLOCKING, CROSSING])
def test_adversarial_common_rules(paradigm):
    params = AdversarialLayout()
    pose, goal, hs = adversarial(paradigm, seed=paradigm)
    assert pose.shape == (B, N, 3) and goal.shape == (B, 1, 2)
    assert pose.dtype == torch.float32 and goal.dtype == torch.float32
    assert bool(torch.isfinite(pose).all()) and bool(torch.isfinite(goal).all())
    assert_no_overlap(pose, hs)
    assert_inside(pose, hs, 10.0)
    # The circumscribed circles are min_spacing apart (the documented spacing rule, for any heading).
    r = hs * math.sqrt(2.0)
    gap = torch.cdist(pose[..., :2], pose[..., :2]) - r[:, :, None] - r[:, None, :]
    gap = gap + torch.eye(N) * 1e9
    assert float(gap.min()) >= params.min_spacing - EPS
    # Goal distance within goal_distance, goal inside the arena by wall_margin.
    d = torch.linalg.vector_norm(goal[:, 0] - pose[:, 0, :2], dim=-1)
    lo, hi = params.goal_distance
    assert float(d.min()) >= lo - EPS and float(d.max()) <= hi + EPS
    assert float(goal.abs().max()) <= 10.0 - params.wall_margin + EPS
    # Adversaries face the protagonist.
    to_start = pose[:, :1, :2] - pose[:, 1:, :2]
    facing = torch.atan2(to_start[..., 1], to_start[..., 0])
    err = wrap_angle(pose[:, 1:, 2] - facing).abs()
    assert float(err.max()) < 1e-4
    # The protagonist's heading is spread over the circle (uniform), not fixed.
    th = pose[:, 0, 2]
    assert float(th.min()) < -2.5 and float(th.max()) > 2.5


def test_chasing_adversaries_on_ring_around_protagonist():
    params = AdversarialLayout()
    pose, _, _ = adversarial(CHASING, seed=10)
    rel = pose[:, 1:, :2] - pose[:, :1, :2]
    r = torch.linalg.vector_norm(rel, dim=-1)
    lo, hi = params.chase_radius
    assert float(r.min()) >= lo - EPS and float(r.max()) <= hi + EPS
    # Evenly spread: consecutive adversaries 2 pi / M apart in bearing around the protagonist.
    ang = torch.atan2(rel[..., 1], rel[..., 0])
    step = wrap_angle(ang[:, 1:] - ang[:, :-1])
    torch.testing.assert_close(step, torch.full_like(step, 2 * PI / (N - 1)), atol=1e-4, rtol=0)


def test_blocking_adversaries_near_goal_between_start_and_goal():
    params = AdversarialLayout()
    pose, goal, _ = adversarial(BLOCKING, seed=11)
    rel = pose[:, 1:, :2] - goal
    r = torch.linalg.vector_norm(rel, dim=-1)
    lo, hi = params.block_radius
    assert float(r.min()) >= lo - EPS and float(r.max()) <= hi + EPS
    # Within block_spread of the goal -> start direction.
    back = goal[:, 0] - pose[:, 0, :2]
    back_angle = torch.atan2(-back[:, 1], -back[:, 0])
    off = wrap_angle(torch.atan2(rel[..., 1], rel[..., 0]) - back_angle[:, None]).abs()
    assert float(off.max()) <= params.block_spread + 1e-4


def test_crossing_goal_lies_behind_the_adversaries():
    params = AdversarialLayout()
    pose, goal, _ = adversarial(CROSSING, seed=12)
    start = pose[:, 0, :2]
    path = goal[:, 0] - start
    dist = torch.linalg.vector_norm(path, dim=-1)
    u = path / dist[:, None]
    along = ((pose[:, 1:, :2] - start[:, None]) * u[:, None]).sum(-1)  # [B, M]
    assert bool((along < dist[:, None]).all())  # the goal is beyond every adversary
    assert bool((along > 0).all())  # and the adversaries are ahead of the start
    # Around cross_fraction of the way (+-0.25 m jitter).
    frac = dist[:, None] * params.cross_fraction
    assert float((along - frac).abs().max()) <= 0.25 + 1e-4
    # Spread across the path: the outer adversaries lie on opposite sides.
    lateral = (pose[:, 1:, :2] - start[:, None]) * torch.stack((-u[:, 1], u[:, 0]), -1)[:, None]
    lateral = lateral.sum(-1)
    assert bool((lateral[:, 0] < 0).all()) and bool((lateral[:, -1] > 0).all())


def test_mixed_paradigms_per_row():
    paradigm = torch.arange(B) % 3
    pose, goal, hs = adversarial(paradigm, seed=13)
    assert_no_overlap(pose, hs)
    assert_inside(pose, hs, 10.0)
    chase = paradigm == CHASING
    r = torch.linalg.vector_norm(pose[chase, 1:, :2] - pose[chase, :1, :2], dim=-1)
    assert float(r.max()) <= 2.0 + EPS
    block = paradigm == BLOCKING
    r = torch.linalg.vector_norm(pose[block, 1:, :2] - goal[block], dim=-1)
    assert float(r.max()) <= 2.0 + EPS and float(r.min()) >= 1.0 - EPS


def test_adversarial_respects_obstacles():
    obs = Obstacles(
        torch.tensor([[0.0, 0.0], [4.0, -4.0], [-5.0, 3.0]]),
        torch.tensor([0.0, 0.7, -0.3]),
        torch.tensor([[2.0, 2.0], [1.0, 0.3], [0.5, 1.5]]),
    )
    ar = arena(10.0, obs)
    pose, goal, hs = adversarial(torch.arange(128) % 3, seed=14, half_size=sizes(14, b=128), ar=ar)
    xy, th, h = pose[..., :2], pose[..., 2], square_half(hs)
    b = xy.shape[0]
    hit = boxes_overlap(
        xy, th, h, obs.center.expand(b, -1, -1), obs.angle.expand(b, -1), obs.half.expand(b, -1, -1)
    )
    assert not bool(hit.any())
    g = goal
    in_obs = boxes_overlap(
        g,
        torch.zeros(b, 1),
        torch.zeros(b, 1, 2),
        obs.center.expand(b, -1, -1),
        obs.angle.expand(b, -1),
        obs.half.expand(b, -1, -1),
    )
    assert not bool(in_obs.any())
    assert_no_overlap(pose, hs)


def test_adversarial_deterministic_per_generator_seed():
    paradigm = torch.arange(64) % 3
    hs = sizes(20, b=64)
    a = adversarial(paradigm, seed=5, half_size=hs)
    b = adversarial(paradigm, seed=5, half_size=hs)
    c = adversarial(paradigm, seed=6, half_size=hs)
    assert torch.equal(a[0], b[0]) and torch.equal(a[1], b[1])
    assert not torch.equal(a[0], c[0])
    # Same stream continues deterministically too: two draws from one generator equal two from a twin.
    g1, g2 = torch.Generator().manual_seed(9), torch.Generator().manual_seed(9)
    mask = torch.ones(64, dtype=torch.bool)
    out1 = [sample_adversarial(g1, paradigm, hs, arena(), AdversarialLayout(), mask) for _ in range(2)]
    out2 = [sample_adversarial(g2, paradigm, hs, arena(), AdversarialLayout(), mask) for _ in range(2)]
    for (p1, q1), (p2, q2) in zip(out1, out2):
        assert torch.equal(p1, p2) and torch.equal(q1, q2)
    assert not torch.equal(out1[0][0], out1[1][0])
    # The global RNG is not used.
    torch.manual_seed(0)
    before = torch.rand(1)
    torch.manual_seed(0)
    adversarial(paradigm, seed=5, half_size=hs)
    assert torch.equal(torch.rand(1), before)


def test_adversarial_only_masked_rows_are_guaranteed():
    # Unmasked rows hold agents too big to ever fit; the call must still succeed and return them.
    hs = sizes(30, b=32)
    hs[16:] = 3.0
    mask = torch.zeros(32, dtype=torch.bool)
    mask[:16] = True
    pose, goal, _ = adversarial(CHASING, seed=30, half_size=hs, mask=mask)
    assert pose.shape == (32, N, 3) and goal.shape == (32, 1, 2)
    assert bool(torch.isfinite(pose).all())
    assert_no_overlap(pose, hs, rows=mask)
    assert_inside(pose, hs, 10.0, rows=mask)
    # The unmasked rows are indeed invalid (they were returned, not fixed).
    xy, th, h = pose[16:, :, :2], pose[16:, :, 2], square_half(hs[16:])
    assert bool(boxes_outside_arena(xy, th, h, 10.0).any()) or bool(
        (boxes_overlap(xy, th, h, xy, th, h) & ~torch.eye(N, dtype=torch.bool)).any()
    )
    # With an all-false mask nothing is checked and nothing raises.
    pose, goal, _ = adversarial(
        CHASING, seed=30, half_size=torch.full((4, N), 3.0), mask=torch.zeros(4, dtype=torch.bool)
    )
    assert pose.shape == (4, N, 3)


def test_adversarial_redraws_only_bad_rows():
    # An all-false mask returns the first draw untouched; with a full mask only its bad rows change.
    params = AdversarialLayout()
    hs = sizes(31, b=64)
    first, goal0, _ = adversarial(BLOCKING, seed=31, half_size=hs, mask=torch.zeros(64, dtype=torch.bool))
    bad0 = placement_violations(first, hs, goal0, arena(), params.min_spacing, params.wall_margin)
    assert 0 < int(bad0.sum()) < 64  # some rows needed a redraw, some did not
    full, goal_full, _ = adversarial(BLOCKING, seed=31, half_size=hs)
    assert torch.equal(full[~bad0], first[~bad0]) and torch.equal(goal_full[~bad0], goal0[~bad0])
    assert not (full[bad0] == first[bad0]).flatten(1).all(-1).any()
    assert not bool(
        placement_violations(full, hs, goal_full, arena(), params.min_spacing, params.wall_margin).any()
    )


def test_adversarial_single_adversary():
    hs = sizes(40, b=64, n=2)
    for p in (CHASING, BLOCKING, CROSSING):
        pose, goal, _ = adversarial(p, seed=40, half_size=hs)
        assert pose.shape == (64, 2, 3) and goal.shape == (64, 1, 2)
        assert_no_overlap(pose, hs)
        assert_inside(pose, hs, 10.0)


def test_impossible_layout_raises():
    with pytest.raises(LayoutError):
        adversarial(CHASING, seed=0, half_size=sizes(0, b=8), ar=arena(1.5))
    gen = torch.Generator().manual_seed(0)
    with pytest.raises(LayoutError):
        sample_random(
            gen, torch.full((4, 8), 0.3), arena(1.5), (0.5, 1.0), 0.2, 0.3, torch.ones(4, dtype=torch.bool)
        )


# ------------------------------------------------------------------------------------- fixed scenarios


def test_swap6_starts_and_antipodal_goals():
    pose, goal = swap6(torch.full((3, 6), 0.2))
    assert pose.shape == (3, 6, 3) and goal.shape == (3, 6, 2)
    starts = {(round(x, 2), round(y, 2)) for x, y in pose[0, :, :2].tolist()}
    assert starts == {(7.73, -2.07), (7.73, 2.07), (8.0, 0.0), (-7.73, 2.07), (-8.0, 0.0), (-7.73, -2.07)}
    torch.testing.assert_close(goal, -pose[..., :2])
    assert torch.equal(pose[0], pose[2])  # same for every row
    # Facing their goals.
    d = goal - pose[..., :2]
    torch.testing.assert_close(pose[..., 2], torch.atan2(d[..., 1], d[..., 0]))
    # Each start is a goal of another robot; no two starts overlap.
    r = torch.linalg.vector_norm(pose[..., :2], dim=-1)
    torch.testing.assert_close(r, torch.full_like(r, 8.0), atol=3e-3, rtol=0)
    assert_no_overlap(pose, torch.full((3, 6), 0.2))
    # The result does not alias between rows.
    pose[0, 0, 0] = 100.0
    assert pose[1, 0, 0].item() != 100.0


@pytest.mark.parametrize("n", [2, 5, 8])
def test_circle_layout(n):
    radius = 4.0
    pose, goal = circle(torch.full((2, n), 0.2, dtype=torch.float64), radius)
    assert pose.shape == (2, n, 3) and goal.shape == (2, n, 2)
    assert pose.dtype == torch.float64
    r = torch.linalg.vector_norm(pose[..., :2], dim=-1)
    torch.testing.assert_close(r, torch.full_like(r, radius))
    torch.testing.assert_close(goal, -pose[..., :2])
    ang = torch.atan2(pose[0, :, 1], pose[0, :, 0])
    step = wrap_angle(ang.roll(-1) - ang)
    torch.testing.assert_close(step, torch.full_like(step, 2 * PI / n), atol=1e-12, rtol=0)
    # Facing the centre: the heading points from the start to the origin.
    facing = torch.atan2(-pose[..., 1], -pose[..., 0])
    err = wrap_angle(pose[..., 2] - facing).abs()
    assert float(err.max()) < 1e-9
    pose[0, 0, 0] = 100.0
    assert pose[1, 0, 0].item() != 100.0


def test_circle_headings_are_wrapped():
    pose, _ = circle(torch.full((1, 6), 0.2), 4.0)
    th = pose[..., 2]
    assert bool((th > -PI).all()) and bool((th <= PI).all())


# --------------------------------------------------------------------------------------- sample_random


def test_sample_random_spacing_and_ranges():
    b, n = 128, 5
    hs = sizes(50, b=b, n=n)
    gen = torch.Generator().manual_seed(50)
    min_spacing, wall_margin, gd = 0.4, 1.0, (2.0, 4.0)
    mask = torch.ones(b, dtype=torch.bool)
    pose, goal = sample_random(gen, hs, arena(6.0), gd, wall_margin, min_spacing, mask)
    assert pose.shape == (b, n, 3) and goal.shape == (b, n, 2)
    r = hs * math.sqrt(2.0)
    gap = torch.cdist(pose[..., :2], pose[..., :2]) - r[:, :, None] - r[:, None, :] + torch.eye(n) * 1e9
    assert float(gap.min()) >= min_spacing - EPS
    assert_no_overlap(pose, hs)
    assert_inside(pose, hs, 6.0)
    g = torch.cdist(goal, goal) + torch.eye(n) * 1e9
    assert bool((g >= min_spacing + 2 * hs.amax(-1)[:, None, None] - EPS).all())
    d = torch.linalg.vector_norm(goal - pose[..., :2], dim=-1)
    assert float(d.min()) >= gd[0] - EPS and float(d.max()) <= gd[1] + EPS
    assert float(goal.abs().max()) <= 6.0 - wall_margin + EPS
    # Deterministic.
    again = sample_random(
        torch.Generator().manual_seed(50), hs, arena(6.0), gd, wall_margin, min_spacing, mask
    )
    assert torch.equal(again[0], pose) and torch.equal(again[1], goal)


def test_a_circle_too_small_for_its_robots_is_a_layout_error():
    # 0.2 m robots, 4 m radius: 100 fit (neighbours 0.25 m apart), 200 would start overlapping.
    circle(torch.full((1, 100), 0.1), 4.0)
    with pytest.raises(LayoutError, match=r"circle of radius 4\.0 m cannot hold 200 robots"):
        circle(torch.full((1, 200), 0.1), 4.0)


def test_sample_ring_is_a_circle_crossing_with_drawn_radius_centre_and_spacing():
    b, n, half = 64, 8, 10.0
    hs = torch.full((b, n), 0.1)
    gen = torch.Generator().manual_seed(7)
    mask = torch.ones(b, dtype=torch.bool)
    wall_margin, radius = 5.0, (2.5, 4.0)
    pose, goal = sample_ring(gen, hs, arena(half), radius, wall_margin, 0.3, mask, jitter=0.5)
    assert pose.shape == (b, n, 3) and goal.shape == (b, n, 2)
    centre = (pose[..., :2] + goal) / 2  # goals antipodal: every robot's midpoint is the centre
    torch.testing.assert_close(centre, centre[:, :1].expand(-1, n, -1), atol=1e-5, rtol=0)
    r = torch.linalg.vector_norm(pose[..., :2] - centre, dim=-1)
    torch.testing.assert_close(r, r[:, :1].expand(-1, n), atol=1e-5, rtol=0)  # one ring a row
    assert float(r.min()) >= radius[0] - EPS and float(r.max()) <= radius[1] + EPS
    assert float(r[:, 0].std()) > 0.2 and float(centre[:, 0].std()) > 0.2  # drawn per row
    # Starts and goals inside the central 2 x (10 - 5) m square; facing the centre.
    assert float(pose[..., :2].abs().max()) <= half - wall_margin + EPS
    assert float(goal.abs().max()) <= half - wall_margin + EPS
    to_centre = torch.atan2(*(centre - pose[..., :2]).flip(-1).unbind(-1))
    assert float(wrap_angle(pose[..., 2] - to_centre).abs().max()) < 1e-4
    # Neighbours keep at least (1 - jitter) of the even spacing 2 pi / n.
    angle = torch.atan2(*(pose[..., :2] - centre).flip(-1).unbind(-1)).sort(-1).values
    gaps = torch.diff(torch.cat((angle, angle[:, :1] + 2 * PI), -1), dim=-1)
    assert float(gaps.min()) >= (2 * PI / n) * 0.5 - 1e-4
    assert float(gaps.std()) > 0.01  # not the even circle
    assert_no_overlap(pose, hs)
    again = sample_ring(
        torch.Generator().manual_seed(7), hs, arena(half), radius, wall_margin, 0.3, mask, 0.5
    )
    assert torch.equal(again[0], pose) and torch.equal(again[1], goal)
