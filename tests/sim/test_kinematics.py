"""Unicycle kinematics (exact arc integration) and command clipping."""

from __future__ import annotations

import math

import pytest
import torch

from navrl.sim.kinematics import clip_commands, unicycle_step

PI = math.pi
F64 = torch.float64


def t64(x) -> torch.Tensor:
    return torch.tensor(x, dtype=F64)


@pytest.mark.parametrize("theta", [0.0, PI / 2, -PI / 3, 2.5, PI])
@pytest.mark.parametrize("v", [1.0, 0.37, -0.5])
def test_straight_line_moves_v_dt_along_heading(theta, v):
    dt = 0.1
    pose = t64([[[1.0, -2.0, theta]]])
    vel = t64([[[v, 0.0]]])
    out = unicycle_step(pose, vel, dt)
    expected = t64([[[1.0 + v * dt * math.cos(theta), -2.0 + v * dt * math.sin(theta), theta]]])
    torch.testing.assert_close(out, expected, atol=1e-12, rtol=0)


def test_zero_command_is_identity():
    pose = t64([[[0.3, 0.4, 1.2], [-5.0, 2.0, -3.0]]])
    out = unicycle_step(pose, torch.zeros(1, 2, 2, dtype=F64), 0.1)
    torch.testing.assert_close(out, pose, atol=1e-15, rtol=0)


def test_turn_in_place():
    pose = t64([[[1.0, 1.0, 0.5]]])
    out = unicycle_step(pose, t64([[[0.0, 2.0]]]), 0.1)
    torch.testing.assert_close(out, t64([[[1.0, 1.0, 0.7]]]), atol=1e-12, rtol=0)


def test_quarter_circle_arc_is_exact():
    # v = 1, omega = 1: circle of radius 1 centred at (0, 1); after pi/2 s the robot is at (1, 1).
    out = unicycle_step(t64([[[0.0, 0.0, 0.0]]]), t64([[[1.0, 1.0]]]), PI / 2)
    torch.testing.assert_close(out, t64([[[1.0, 1.0, PI / 2]]]), atol=1e-12, rtol=0)


def test_quarter_circle_arc_float32():
    out = unicycle_step(torch.tensor([[[0.0, 0.0, 0.0]]]), torch.tensor([[[1.0, 1.0]]]), PI / 2)
    assert out.dtype == torch.float32
    torch.testing.assert_close(out, torch.tensor([[[1.0, 1.0, PI / 2]]]), atol=1e-6, rtol=0)


def test_clockwise_half_circle():
    # v = 2, omega = -1 (radius 2, clockwise): centre at (0, -2), after pi s at (0, -4) facing -x.
    out = unicycle_step(t64([[[0.0, 0.0, 0.0]]]), t64([[[2.0, -1.0]]]), PI)
    assert out[0, 0, 0].item() == pytest.approx(0.0, abs=1e-12)
    assert out[0, 0, 1].item() == pytest.approx(-4.0, abs=1e-12)
    assert abs(out[0, 0, 2].item()) == pytest.approx(PI, abs=1e-12)  # -pi wraps to +pi
    assert out[0, 0, 2].item() > 0


def test_stays_on_the_circle_of_curvature():
    gen = torch.Generator().manual_seed(0)
    pose = torch.rand(64, 3, 3, generator=gen, dtype=F64) * t64([4.0, 4.0, 2 * PI]) - t64([2.0, 2.0, PI])
    v = torch.rand(64, 3, generator=gen, dtype=F64) * 2 - 0.5
    w = torch.rand(64, 3, generator=gen, dtype=F64) * 4 - 2
    w = torch.where(w.abs() < 0.1, torch.full_like(w, 0.5), w)
    out = unicycle_step(pose, torch.stack((v, w), -1), 0.7)
    r = v / w
    cx = pose[..., 0] - r * torch.sin(pose[..., 2])
    cy = pose[..., 1] + r * torch.cos(pose[..., 2])
    dist = torch.hypot(out[..., 0] - cx, out[..., 1] - cy)
    torch.testing.assert_close(dist, r.abs(), atol=1e-10, rtol=0)


def test_many_small_steps_equal_one_big_step():
    gen = torch.Generator().manual_seed(1)
    pose = torch.rand(16, 4, 3, generator=gen, dtype=F64) * t64([2.0, 2.0, 2 * PI]) - t64([1.0, 1.0, PI])
    vel = torch.rand(16, 4, 2, generator=gen, dtype=F64) * t64([2.0, 4.0]) - t64([0.5, 2.0])
    vel[0, 0, 1] = 0.0  # a straight-line row
    vel[0, 1, 1] = 1e-9  # a nearly straight row
    big = unicycle_step(pose, vel, 2.0)
    small = pose
    for _ in range(200):
        small = unicycle_step(small, vel, 0.01)
    torch.testing.assert_close(small[..., :2], big[..., :2], atol=1e-9, rtol=0)
    dtheta = torch.remainder(small[..., 2] - big[..., 2] + PI, 2 * PI) - PI
    torch.testing.assert_close(dtheta, torch.zeros_like(dtheta), atol=1e-9, rtol=0)


def test_small_omega_limit_is_continuous():
    pose = t64([[[0.0, 0.0, 0.3]]])
    straight = unicycle_step(pose, t64([[[1.0, 0.0]]]), 0.1)
    for w in (1e-6, -1e-6, 1e-12):
        near = unicycle_step(pose, t64([[[1.0, w]]]), 0.1)
        assert bool(torch.isfinite(near).all())
        torch.testing.assert_close(near, straight, atol=1e-6, rtol=0)


def test_heading_is_wrapped():
    pose = t64([[[0.0, 0.0, 3.0], [0.0, 0.0, -3.0], [0.0, 0.0, PI - 0.05]]])
    vel = t64([[[0.0, 1.0], [0.0, -1.0], [0.0, 0.5]]])
    out = unicycle_step(pose, vel, 1.0)
    expected = t64([4.0 - 2 * PI, -4.0 + 2 * PI, PI - 0.05 + 0.5 - 2 * PI])
    torch.testing.assert_close(out[0, :, 2], expected, atol=1e-12, rtol=0)
    gen = torch.Generator().manual_seed(2)
    pose = torch.rand(100, 5, 3, generator=gen, dtype=F64) * 2 * PI - PI
    vel = torch.randn(100, 5, 2, generator=gen, dtype=F64) * 20
    th = unicycle_step(pose, vel, 0.5)[..., 2]
    assert bool((th > -PI).all()) and bool((th <= PI).all())


def test_batch_shapes_preserved():
    pose = torch.zeros(2, 3, 4, 3)
    out = unicycle_step(pose, torch.ones(2, 3, 4, 2), 0.1)
    assert out.shape == (2, 3, 4, 3)
    assert out.dtype == torch.float32


def test_clip_commands_scalar_box():
    cmd = t64([[[2.0, -3.0], [0.1, 0.2], [-1.0, 5.0]]])
    low, high = t64([0.0, -1.0]), t64([1.0, 1.0])
    out = clip_commands(cmd, low, high)
    torch.testing.assert_close(out, t64([[[1.0, -1.0], [0.1, 0.2], [0.0, 1.0]]]), atol=0, rtol=0)


def test_clip_commands_per_agent_boxes():
    # Agent 0 a navigator (v in [0, 0.5]), agent 1 an adversary (v in [-1, 1.5]); both omega in [-1, 1].
    low = t64([[0.0, -1.0], [-1.0, -1.0]])
    high = t64([[0.5, 1.0], [1.5, 1.0]])
    cmd = t64([[[1.0, 2.0], [1.0, -2.0]], [[-2.0, 0.3], [-2.0, 0.3]]])  # [B=2, N=2, 2]
    out = clip_commands(cmd, low, high)
    expected = t64([[[0.5, 1.0], [1.0, -1.0]], [[0.0, 0.3], [-1.0, 0.3]]])
    torch.testing.assert_close(out, expected, atol=0, rtol=0)
    # Values inside the box pass through unchanged; the result is always inside the box.
    gen = torch.Generator().manual_seed(3)
    cmd = torch.randn(50, 2, 2, generator=gen, dtype=F64) * 3
    out = clip_commands(cmd, low, high)
    assert bool((out >= low).all()) and bool((out <= high).all())
    inside = (cmd >= low) & (cmd <= high)
    assert bool((out[inside] == cmd[inside]).all())
