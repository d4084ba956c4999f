"""Geometry helpers against hand-computed values: angle wrapping, local frames, polar goals, corners."""

from __future__ import annotations

import math

import pytest
import torch

from navrl.sim.geometry import box_corners, polar, square_half, to_local_frame, wrap_angle

PI = math.pi
F64 = torch.float64


def t64(x) -> torch.Tensor:
    return torch.tensor(x, dtype=F64)


# ---------------------------------------------------------------------------------------------- wrap_angle


@pytest.mark.parametrize(
    ("angle", "expected"),
    [
        (PI, PI),  # the upper end is kept
        (-PI, PI),  # the lower end is excluded and maps to +pi
        (3 * PI, PI),
        (-3 * PI, PI),
        (5 * PI, PI),
        (2 * PI, 0.0),
        (-2 * PI, 0.0),
        (0.0, 0.0),
        (PI / 2, PI / 2),
        (-PI / 2, -PI / 2),
        (3 * PI / 2, -PI / 2),
        (-3 * PI / 2, PI / 2),
        (PI + 0.1, -PI + 0.1),
        (-PI - 0.1, PI - 0.1),
        (7.0, 7.0 - 2 * PI),
        (-100.0, -100.0 + 32 * PI),
    ],
)
def test_wrap_angle_hand_values(angle, expected):
    got = wrap_angle(t64(angle))
    assert got.item() == pytest.approx(expected, abs=1e-12)


def test_wrap_angle_range_and_equivalence_float64():
    gen = torch.Generator().manual_seed(0)
    a = (torch.rand(10_000, generator=gen, dtype=F64) - 0.5) * 200.0
    a = torch.cat((a, t64([PI, -PI, 3 * PI, -3 * PI, 0.0, 1e-300, -1e-300])))
    w = wrap_angle(a)
    assert bool((w > -PI).all()) and bool((w <= PI).all())
    # Same direction: differs from the input by an integer number of turns.
    turns = (a - w) / (2 * PI)
    torch.testing.assert_close(turns, turns.round(), atol=1e-9, rtol=0)
    # Already-wrapped angles are unchanged (up to the rounding of adding and removing pi).
    inside = a[(a > -PI) & (a <= PI)]
    torch.testing.assert_close(wrap_angle(inside), inside, atol=1e-14, rtol=0)


def test_wrap_angle_range_float32():
    gen = torch.Generator().manual_seed(1)
    a = (torch.rand(10_000, generator=gen) - 0.5) * 100.0
    a = torch.cat((a, torch.tensor([PI, -PI, 3 * PI, -3 * PI])))
    w = wrap_angle(a)
    assert w.dtype == torch.float32
    pi32 = torch.tensor(PI, dtype=torch.float32)
    assert bool((w > -pi32).all()) and bool((w <= pi32).all())
    # -pi itself maps to +pi, not to -pi.
    assert wrap_angle(torch.tensor(-PI, dtype=torch.float32)).item() > 0


def test_wrap_angle_keeps_shape():
    a = torch.zeros(2, 3, 4, dtype=F64) + 4.0
    assert wrap_angle(a).shape == (2, 3, 4)


# ------------------------------------------------------------------------------------------ to_local_frame


def test_to_local_frame_identity_pose():
    pts = t64([[[1.0, 2.0], [-3.0, 0.5]]])
    pose = t64([[0.0, 0.0, 0.0]])
    torch.testing.assert_close(to_local_frame(pts, pose), pts)


def test_to_local_frame_hand_values():
    # Robot at (1, 1) facing +y (theta = pi/2).
    pose = t64([[1.0, 1.0, PI / 2]])
    pts = t64([[[1.0, 3.0], [0.0, 1.0], [2.0, 1.0], [1.0, 0.0]]])
    local = to_local_frame(pts, pose)
    expected = t64([[[2.0, 0.0], [0.0, 1.0], [0.0, -1.0], [-1.0, 0.0]]])  # ahead, left, right, behind
    torch.testing.assert_close(local, expected, atol=1e-12, rtol=0)


def test_to_local_frame_rotation_by_45_degrees():
    pose = t64([[0.0, 0.0, PI / 4]])
    pts = t64([[[1.0, 1.0], [-1.0, 1.0]]])
    local = to_local_frame(pts, pose)
    r2 = math.sqrt(2.0)
    torch.testing.assert_close(local, t64([[[r2, 0.0], [0.0, r2]]]), atol=1e-12, rtol=0)


def test_to_local_frame_batched_inverse_of_rotation():
    gen = torch.Generator().manual_seed(2)
    pose = torch.rand(5, 7, 3, generator=gen, dtype=F64) * t64([10.0, 10.0, 2 * PI]) - t64([5.0, 5.0, PI])
    local = torch.randn(5, 7, 4, 2, generator=gen, dtype=F64)
    c, s = torch.cos(pose[..., 2])[..., None], torch.sin(pose[..., 2])[..., None]
    world = torch.stack(
        (
            pose[..., None, 0] + c * local[..., 0] - s * local[..., 1],
            pose[..., None, 1] + s * local[..., 0] + c * local[..., 1],
        ),
        dim=-1,
    )
    got = to_local_frame(world, pose)
    assert got.shape == (5, 7, 4, 2)
    torch.testing.assert_close(got, local, atol=1e-10, rtol=0)
    # Distances are preserved.
    torch.testing.assert_close(
        torch.linalg.vector_norm(got, dim=-1),
        torch.linalg.vector_norm(world - pose[..., None, :2], dim=-1),
    )


# ------------------------------------------------------------------------------------------------- polar


@pytest.mark.parametrize(
    ("local", "dist", "bearing"),
    [
        ((2.0, 0.0), 2.0, 0.0),  # straight ahead
        ((0.0, 3.0), 3.0, PI / 2),  # to the left
        ((0.0, -1.5), 1.5, -PI / 2),  # to the right
        ((-1.0, 0.0), 1.0, PI),  # behind: +pi, not -pi
        ((-1.0, -0.0), 1.0, PI),  # negative zero must still give +pi
        ((1.0, 1.0), math.sqrt(2.0), PI / 4),
        ((-1.0, -1.0), math.sqrt(2.0), -3 * PI / 4),
        ((3.0, 4.0), 5.0, math.atan2(4.0, 3.0)),
    ],
)
def test_polar_hand_values(local, dist, bearing):
    got = polar(t64(local))
    assert got.shape == (2,)
    assert got[0].item() == pytest.approx(dist, abs=1e-12)
    assert got[1].item() == pytest.approx(bearing, abs=1e-12)


def test_goal_in_agent_frame_straight_ahead_and_left():
    # Robot at (2, -1) heading pi/2; goal 3 m ahead is (2, 2); goal 1 m to the left is (1, -1).
    pose = t64([[2.0, -1.0, PI / 2]])
    goals = t64([[[2.0, 2.0], [1.0, -1.0], [3.0, -1.0], [2.0, -4.0]]])
    pg = polar(to_local_frame(goals, pose))
    expected = t64([[[3.0, 0.0], [1.0, PI / 2], [1.0, -PI / 2], [3.0, PI]]])
    torch.testing.assert_close(pg, expected, atol=1e-12, rtol=0)


def test_polar_bearing_range():
    gen = torch.Generator().manual_seed(3)
    v = torch.randn(1000, 2, generator=gen, dtype=F64)
    pg = polar(v)
    assert bool((pg[:, 1] > -PI).all()) and bool((pg[:, 1] <= PI).all())
    back = torch.stack((pg[:, 0] * torch.cos(pg[:, 1]), pg[:, 0] * torch.sin(pg[:, 1])), -1)
    torch.testing.assert_close(back, v, atol=1e-12, rtol=0)


# ------------------------------------------------------------------------------------ box_corners / halves


def test_box_corners_axis_aligned_order():
    c = box_corners(t64([1.0, 2.0]), t64(0.0), t64([0.5, 0.25]))
    expected = t64([[1.5, 2.25], [0.5, 2.25], [0.5, 1.75], [1.5, 1.75]])  # CCW from (+hx, +hy)
    torch.testing.assert_close(c, expected, atol=1e-12, rtol=0)


def test_box_corners_rotated_45():
    h = 0.2
    c = box_corners(t64([2.0, 0.0]), t64(PI / 4), t64([h, h]))
    d = h * math.sqrt(2.0)
    expected = t64([[2.0, d], [2.0 - d, 0.0], [2.0, -d], [2.0 + d, 0.0]])
    torch.testing.assert_close(c, expected, atol=1e-12, rtol=0)


def test_box_corners_batched_ccw_area_and_centroid():
    gen = torch.Generator().manual_seed(4)
    center = torch.randn(3, 5, 2, generator=gen, dtype=F64)
    angle = torch.rand(3, 5, generator=gen, dtype=F64) * 10 - 5
    half = torch.rand(3, 5, 2, generator=gen, dtype=F64) + 0.1
    c = box_corners(center, angle, half)
    assert c.shape == (3, 5, 4, 2)
    x, y = c[..., 0], c[..., 1]
    area = 0.5 * (x * y.roll(-1, -1) - x.roll(-1, -1) * y).sum(-1)  # shoelace, > 0 when CCW
    torch.testing.assert_close(area, 4 * half[..., 0] * half[..., 1])
    torch.testing.assert_close(c.mean(-2), center)


def test_square_half():
    h = t64([[0.1, 0.3]])
    sh = square_half(h)
    assert sh.shape == (1, 2, 2)
    torch.testing.assert_close(sh, t64([[[0.1, 0.1], [0.3, 0.3]]]))
