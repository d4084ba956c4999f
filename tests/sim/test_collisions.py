"""Collisions: separating-axis box overlap, wall contact and World.contacts against shapely."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
import torch

from navrl.sim.geometry import box_corners, boxes_outside_arena, boxes_overlap, square_half
from navrl.sim.layouts import Arena, Obstacles
from navrl.sim.world import World

PI = math.pi
F64 = torch.float64
R2 = math.sqrt(2.0)


def t64(x) -> torch.Tensor:
    return torch.tensor(x, dtype=F64)


def overlap_pair(ca, aa, ha, cb, ab, hb) -> bool:
    """boxes_overlap of two single boxes (half extents as scalars for squares or pairs)."""

    def half(h):
        return t64([h, h] if isinstance(h, float) else h)[None]

    out = boxes_overlap(t64([ca]), t64([aa]), half(ha), t64([cb]), t64([ab]), half(hb))
    assert out.shape == (1, 1)
    return bool(out[0, 0])


def polygons(center, angle, half):
    """Shapely polygons (numpy object array [...]) of boxes given as torch tensors."""
    return shapely.polygons(box_corners(center, angle, half).double().numpy())


def random_boxes(gen, b, n, spread, square=True, dtype=F64):
    center = (torch.rand(b, n, 2, generator=gen, dtype=F64) * 2 - 1) * spread
    angle = (torch.rand(b, n, generator=gen, dtype=F64) * 2 - 1) * PI
    if square:
        half = square_half(torch.rand(b, n, generator=gen, dtype=F64) * 0.4 + 0.1)
    else:
        half = torch.rand(b, n, 2, generator=gen, dtype=F64) * 0.6 + 0.05
    return center.to(dtype), angle.to(dtype), half.to(dtype)


# ------------------------------------------------------------------------------------------- hand cases


def test_axis_aligned_squares_just_apart_and_just_overlapping():
    assert not overlap_pair([0.0, 0.0], 0.0, 0.5, [1.001, 0.0], 0.0, 0.5)
    assert overlap_pair([0.0, 0.0], 0.0, 0.5, [0.999, 0.0], 0.0, 0.5)
    assert not overlap_pair([0.0, 0.0], 0.0, 0.5, [0.0, -1.001], 0.0, 0.5)
    assert overlap_pair([0.0, 0.0], 0.0, 0.5, [0.0, -0.999], 0.0, 0.5)
    # Touching counts as a contact.
    assert overlap_pair([0.0, 0.0], 0.0, 0.5, [1.0, 0.0], 0.0, 0.5)
    # Diagonal neighbours: apart on both axes, and apart on one axis only.
    assert not overlap_pair([0.0, 0.0], 0.0, 0.5, [1.01, 1.01], 0.0, 0.5)
    assert not overlap_pair([0.0, 0.0], 0.0, 0.5, [0.5, 1.01], 0.0, 0.5)
    assert overlap_pair([0.0, 0.0], 0.0, 0.5, [0.99, 0.99], 0.0, 0.5)


def test_rotated_square_corner_pokes_into_square():
    # B rotated 45 deg: its corner reaches 0.5 * sqrt(2) from its centre along x.
    reach = 0.5 * R2
    assert overlap_pair([0.0, 0.0], 0.0, 0.5, [0.5 + reach - 0.05, 0.0], PI / 4, 0.5)
    assert not overlap_pair([0.0, 0.0], 0.0, 0.5, [0.5 + reach + 0.05, 0.0], PI / 4, 0.5)
    # Same with A and B swapped (A's corner into B's face).
    assert overlap_pair([0.5 + reach - 0.05, 0.0], PI / 4, 0.5, [0.0, 0.0], 0.0, 0.5)
    assert not overlap_pair([0.5 + reach + 0.05, 0.0], PI / 4, 0.5, [0.0, 0.0], 0.0, 0.5)


def test_separated_only_along_the_rotated_box_axis():
    # A's corner (0.5, 0.5) faces the flat side of B (rotated 45 deg) along the diagonal. The projections
    # on A's x and y axes overlap, so only B's own axes separate them.
    gap = 0.5 * R2 + 0.5  # A's corner distance + B's face distance, along the diagonal
    u = np.array([1.0, 1.0]) / R2
    for delta, expected in ((0.02, False), (-0.02, True)):
        cb = ((gap + delta) * u).tolist()
        assert overlap_pair([0.0, 0.0], 0.0, 0.5, cb, PI / 4, 0.5) is expected
        assert overlap_pair(cb, PI / 4, 0.5, [0.0, 0.0], 0.0, 0.5) is expected
        # A's own axes alone would not separate them:
        assert abs(cb[0]) < 0.5 + 0.5 * R2


def test_rectangles_cross_shape():
    # Two thin rectangles forming a plus sign overlap though no corner of either lies inside the other.
    assert overlap_pair([0.0, 0.0], 0.0, [1.0, 0.1], [0.0, 0.0], PI / 2, [1.0, 0.1])
    assert overlap_pair([0.0, 0.0], 0.0, [1.0, 0.1], [0.3, 0.2], 1.2, [1.0, 0.1])
    # A long thin bar passing beside a square.
    assert not overlap_pair([0.0, 0.0], 0.0, 0.2, [0.0, 0.35], 0.0, [2.0, 0.1])


def test_overlap_shape_diagonal_and_symmetry():
    gen = torch.Generator().manual_seed(0)
    c, a, h = random_boxes(gen, 30, 5, 1.5)
    m = boxes_overlap(c, a, h, c, a, h)
    assert m.shape == (30, 5, 5)
    assert m.dtype == torch.bool
    assert bool(m.diagonal(dim1=-2, dim2=-1).all())  # a box overlaps itself
    assert bool((m == m.transpose(-1, -2)).all())
    # Different counts on each side.
    m2 = boxes_overlap(c[:, :2], a[:, :2], h[:, :2], c, a, h)
    assert m2.shape == (30, 2, 5)
    assert bool((m2 == m[:, :2]).all())


# ----------------------------------------------------------------------------------- shapely reference


@pytest.mark.parametrize("square", [True, False])
def test_boxes_overlap_matches_shapely(square):
    gen = torch.Generator().manual_seed(1 if square else 2)
    c, a, h = random_boxes(gen, 200, 6, 1.0, square=square)
    got = boxes_overlap(c, a, h, c, a, h).numpy()
    poly = polygons(c, a, h)  # [B, N]
    ref = shapely.intersects(poly[:, :, None], poly[:, None, :])
    iu = np.triu_indices(6, 1)
    pairs_ref = ref[:, iu[0], iu[1]]
    # The sample holds plenty of both outcomes (6000 distinct pairs).
    assert 0.2 < pairs_ref.mean() < 0.8
    mismatch = np.argwhere(got != ref)
    assert mismatch.size == 0, f"{len(mismatch)} mismatches, first at {mismatch[:5].tolist()}"


def test_boxes_overlap_matches_shapely_float32():
    gen = torch.Generator().manual_seed(3)
    c, a, h = random_boxes(gen, 200, 6, 1.5, dtype=torch.float32)
    got = boxes_overlap(c, a, h, c, a, h).numpy()
    poly = polygons(c, a, h)
    ref = shapely.intersects(poly[:, :, None], poly[:, None, :])
    assert (got != ref).sum() == 0


def test_near_contact_pairs_match_shapely():
    # Pairs placed at a random bearing so that they are within +-2 cm of touching.
    gen = torch.Generator().manual_seed(4)
    b = 2000
    ha = torch.rand(b, generator=gen, dtype=F64) * 0.3 + 0.1
    hb = torch.rand(b, generator=gen, dtype=F64) * 0.3 + 0.1
    aa = (torch.rand(b, generator=gen, dtype=F64) * 2 - 1) * PI
    ab = (torch.rand(b, generator=gen, dtype=F64) * 2 - 1) * PI
    bearing = (torch.rand(b, generator=gen, dtype=F64) * 2 - 1) * PI
    pa = shapely.polygons(box_corners(torch.zeros(b, 2, dtype=F64), aa, square_half(ha)).numpy())
    # Touching distance along the bearing, found by bisection on shapely (the reference, not the code).
    lo, hi = np.zeros(b), np.full(b, 2.0)
    u = np.stack((np.cos(bearing.numpy()), np.sin(bearing.numpy())), -1)
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        moved = shapely.polygons(box_corners(t64(mid[:, None] * u), ab, square_half(hb)).numpy())
        hit = shapely.intersects(pa, moved)
        lo, hi = np.where(hit, mid, lo), np.where(hit, hi, mid)
    delta = (torch.rand(b, generator=gen, dtype=F64) * 2 - 1).numpy() * 0.02
    delta = np.where(np.abs(delta) < 1e-4, 1e-4, delta)
    dist = lo + delta
    cb = t64(dist[:, None] * u)
    got = boxes_overlap(
        torch.zeros(b, 1, 2, dtype=F64),
        aa[:, None],
        square_half(ha)[:, None],
        cb[:, None],
        ab[:, None],
        square_half(hb)[:, None],
    )[:, 0, 0].numpy()
    ref = shapely.intersects(pa, shapely.polygons(box_corners(cb, ab, square_half(hb)).numpy()))
    assert 0.3 < ref.mean() < 0.7
    assert (got != ref).sum() == 0
    np.testing.assert_array_equal(got, delta < 0)


def test_boxes_outside_arena_matches_shapely():
    gen = torch.Generator().manual_seed(5)
    half_arena = 2.0
    c, a, h = random_boxes(gen, 300, 4, 2.2, square=False)
    got = boxes_outside_arena(c, a, h, half_arena).numpy()
    assert got.shape == (300, 4)
    arena = shapely.box(-half_arena, -half_arena, half_arena, half_arena)
    ref = ~shapely.contains_properly(arena, polygons(c, a, h))
    assert 0.2 < ref.mean() < 0.8
    assert (got != ref).sum() == 0


def test_wall_contact_hand_cases():
    c = t64([[9.4, 0.0], [9.4, 0.0], [0.0, -9.55], [0.0, -9.55], [-9.5, 0.0], [12.0, 0.0], [0.0, 0.0]])
    a = t64([0.0, PI / 4, 0.0, PI / 4, 0.0, 0.0, 0.3])
    h = square_half(t64([0.5, 0.5, 0.4, 0.4, 0.5, 0.5, 0.5]))
    got = boxes_outside_arena(c, a, h, 10.0).tolist()
    # Axis-aligned at 9.4 reaches 9.9: clear; rotated 45 deg its corner reaches 9.4 + 0.707 > 10.
    # At y = -9.55 with half 0.4: 9.95 clear, rotated 45 deg 10.12 crosses; touching (-9.5 +- 0.5) counts;
    # a box entirely outside counts; one in the middle does not.
    assert got == [False, True, False, True, True, True, False]


# --------------------------------------------------------------------------------------- World.contacts


def test_world_contacts_hand_case():
    w = World(Arena(10.0, Obstacles.empty(dtype=F64)), n_beams=8, max_range=3.5, dtype=F64)
    pose = t64([[[0.0, 0.0, 0.0], [0.35, 0.0, PI / 4], [3.0, 3.0, 0.0], [9.8, 3.0, 0.0]]])
    half = t64([[0.2, 0.2, 0.2, 0.2]])
    ct = w.contacts(pose, half)
    assert ct.agents.shape == (1, 4, 4) and ct.static.shape == (1, 4)
    expected = torch.zeros(4, 4, dtype=torch.bool)
    expected[0, 1] = expected[1, 0] = True  # the rotated corner at x = 0.35 - 0.283 < 0.2
    assert bool((ct.agents[0] == expected).all())
    assert ct.static[0].tolist() == [False, False, False, True]


def test_world_contacts_matches_shapely_with_obstacles():
    gen = torch.Generator().manual_seed(6)
    obs = Obstacles(
        t64([[1.0, 1.0], [-1.5, -0.5], [0.5, -2.0]]),
        t64([0.3, -1.0, PI / 4]),
        t64([[0.6, 0.2], [0.3, 0.8], [0.4, 0.4]]),
    )
    w = World(Arena(3.0, obs), n_beams=8, max_range=3.5, dtype=F64)
    c, a, _ = random_boxes(gen, 100, 5, 2.8)
    half_size = torch.rand(100, 5, generator=gen, dtype=F64) * 0.3 + 0.1
    pose = torch.cat((c, a[..., None]), -1)
    ct = w.contacts(pose, half_size)
    poly = polygons(c, a, square_half(half_size))
    pair_ref = shapely.intersects(poly[:, :, None], poly[:, None, :]) & ~np.eye(5, dtype=bool)
    obs_poly = polygons(obs.center, obs.angle, obs.half)  # [O]
    arena = shapely.box(-3.0, -3.0, 3.0, 3.0)
    static_ref = ~shapely.contains_properly(arena, poly) | shapely.intersects(
        poly[..., None], obs_poly[None, None]
    ).any(-1)
    assert 0.1 < pair_ref.sum(-1).astype(bool).mean() < 0.9
    assert 0.1 < static_ref.mean() < 0.9
    np.testing.assert_array_equal(ct.agents.numpy(), pair_ref)
    np.testing.assert_array_equal(ct.static.numpy(), static_ref)
    assert not bool(ct.agents.diagonal(dim1=-2, dim2=-1).any())
    assert bool((ct.agents == ct.agents.transpose(-1, -2)).all())


def test_world_contacts_extra_batch_dims():
    gen = torch.Generator().manual_seed(7)
    w = World(Arena(3.0, Obstacles(t64([[0.0, 0.0]]), t64([0.0]), t64([[0.5, 0.5]]))), 8, 3.5, dtype=F64)
    c, a, _ = random_boxes(gen, 6, 4, 2.8)
    hs = torch.rand(6, 4, generator=gen, dtype=F64) * 0.3 + 0.1
    pose = torch.cat((c, a[..., None]), -1)
    flat = w.contacts(pose, hs)
    nested = w.contacts(pose.reshape(2, 3, 4, 3), hs.reshape(2, 3, 4))
    assert nested.agents.shape == (2, 3, 4, 4) and nested.static.shape == (2, 3, 4)
    assert bool((nested.agents.reshape(6, 4, 4) == flat.agents).all())
    assert bool((nested.static.reshape(6, 4) == flat.static).all())


def test_world_contacts_unbatched():
    obs = Obstacles(t64([[2.0, 2.0]]), t64([0.0]), t64([[0.5, 0.5]]))
    w = World(Arena(10.0, obs), 8, 3.5, dtype=F64)
    pose = t64([[0.0, 0.0, 0.0], [0.25, 0.0, 0.0], [2.0, 1.6, 0.0]])
    ct = w.contacts(pose, t64([0.1, 0.2, 0.2]))  # no batch dims
    assert ct.agents.shape == (3, 3) and ct.static.shape == (3,)
    assert ct.agents.tolist() == [[False, True, False], [True, False, False], [False, False, False]]
    assert ct.static.tolist() == [False, False, True]  # agent 2's top face y = 1.8 is inside the obstacle
