"""Adversarial layouts with more adversaries than the 3 of training: placed by the same rules, or
refused with a message that names what to change."""

from __future__ import annotations

import math

import pytest
import torch

from navrl.sim.geometry import wrap_angle
from navrl.sim.layouts import (
    BLOCKING,
    CHASING,
    CROSSING,
    AdversarialLayout,
    Arena,
    LayoutError,
    Obstacles,
    placement_violations,
    sample_adversarial,
)

ROWS = 64
ADVERSARY_HALF = 0.2  # tau = 1: side 0.4 m, the largest adversaries
PARAMS = AdversarialLayout()
ARENA = Arena(10.0, Obstacles.empty())


def crowd(paradigm: int, m: int, seed: int = 0) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """ROWS layouts of one paradigm with m adversaries: pose [B, 1+m, 3], goal [B, 1, 2], half [B, 1+m]."""
    half = torch.full((ROWS, 1 + m), ADVERSARY_HALF)
    half[:, 0] = 0.1
    gen = torch.Generator().manual_seed(seed)
    paradigm_rows = torch.full((ROWS,), paradigm)
    pose, goal = sample_adversarial(
        gen, paradigm_rows, half, ARENA, PARAMS, torch.ones(ROWS, dtype=torch.bool)
    )
    return pose, goal, half


# The largest crowds each paradigm's default region holds at tau = 1 (measured: one more fails).
@pytest.mark.parametrize(("paradigm", "m"), [(CHASING, 9), (BLOCKING, 5), (CROSSING, 5)])
def test_larger_crowds_are_spaced_and_keep_their_paradigm(paradigm, m):
    pose, goal, half = crowd(paradigm, m)
    assert pose.shape == (ROWS, 1 + m, 3)
    assert not placement_violations(pose, half, goal, ARENA, PARAMS.min_spacing, PARAMS.wall_margin).any()
    start, adv = pose[:, :1, :2], pose[:, 1:, :2]
    if paradigm == CHASING:  # on the ring around the protagonist, evenly spread in bearing
        r = torch.linalg.vector_norm(adv - start, dim=-1)
        assert (
            float(r.min()) >= PARAMS.chase_radius[0] - 1e-5
            and float(r.max()) <= PARAMS.chase_radius[1] + 1e-5
        )
        rel = adv - start
        step = wrap_angle(torch.diff(torch.atan2(rel[..., 1], rel[..., 0]), dim=-1))
        torch.testing.assert_close(step, torch.full_like(step, 2 * math.pi / m), atol=1e-4, rtol=0)
    elif paradigm == BLOCKING:  # around the goal, within block_spread = pi/2 of the start's direction
        r = torch.linalg.vector_norm(adv - goal, dim=-1)
        assert (
            float(r.min()) >= PARAMS.block_radius[0] - 1e-5
            and float(r.max()) <= PARAMS.block_radius[1] + 1e-5
        )
        toward_start = ((adv - goal) * (start - goal)).sum(-1)  # m^2, >= 0 within pi/2
        assert bool((toward_start > -1e-3).all())
    else:  # across the path, between the start and the goal
        path = goal - start
        dist = torch.linalg.vector_norm(path, dim=-1)
        along = ((adv - start) * path).sum(-1) / dist
        assert bool((along > 0).all()) and bool((along < dist).all())


def test_a_crowd_that_cannot_fit_names_what_to_change():
    with pytest.raises(LayoutError, match=r"12 adversaries .*scenario\.n_adversaries"):
        crowd(BLOCKING, 12)
