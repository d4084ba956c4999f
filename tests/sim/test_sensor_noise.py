"""The LIDAR noise model: range noise statistics and dropped beams on a scan of known geometry."""

from __future__ import annotations

import math

import pytest
import torch

from navrl.sim.layouts import Arena, Obstacles
from navrl.sim.lidar import corrupt_ranges
from navrl.sim.world import World

ROWS, BEAMS = 64, 360


def _world(arena_half: float, max_range: float, **noise: float) -> World:
    return World(Arena(arena_half, Obstacles.empty()), BEAMS, max_range, **noise)


def _at_origin(rows: int = ROWS) -> tuple[torch.Tensor, torch.Tensor]:
    """One sensor at the centre of the arena, heading 0, in every row: pose [B, 1, 3], half [B, 1]."""
    return torch.zeros(rows, 1, 3), torch.full((rows, 1), 0.1)


def _walls_from_origin(arena_half: float) -> torch.Tensor:
    """Hand-computed distance to the square's walls along beam i: half / max(|cos a|, |sin a|)."""
    a = torch.arange(BEAMS, dtype=torch.float64) * (2 * math.pi / BEAMS)
    return (arena_half / torch.maximum(a.cos().abs(), a.sin().abs())).float()


def test_clean_world_scan_is_the_exact_geometry_and_ignores_draws():
    w = _world(2.0, 3.5)
    pose, half = _at_origin(2)
    clean = w.scan(pose, half, 1)
    assert torch.allclose(clean[0, 0], _walls_from_origin(2.0), atol=1e-5)
    # A clean LIDAR uses no draws: passing some changes nothing, bit for bit.
    assert torch.equal(w.scan(pose, half, 1, None, torch.ones(2, 1, BEAMS), torch.zeros(2, 1, BEAMS)), clean)


def test_range_noise_has_zero_mean_and_the_given_std():
    std, gen = 0.1, torch.Generator().manual_seed(0)
    w = _world(2.0, 10.0, noise_std=std)  # every wall 2 to 2.83 m away: no clip at either end
    pose, half = _at_origin()
    normal = torch.randn(ROWS, 1, BEAMS, generator=gen)
    error = w.scan(pose, half, 1, None, normal) - _walls_from_origin(2.0)
    # 23040 draws: the mean's standard error is 0.1 / 152 = 0.00066 m.
    assert abs(float(error.mean())) < 0.003
    assert float(error.std()) == pytest.approx(std, rel=0.03)
    assert torch.allclose(error, std * normal, atol=1e-5)  # exactly the draw, scaled


def test_noise_is_clipped_to_the_sensor_range():
    out = corrupt_ranges(torch.tensor([0.05, 3.4, 9.0]), 3.5, 1.0, normal=torch.tensor([-1.0, 1.0, -1.0]))
    assert out.tolist() == pytest.approx([0.0, 3.5, 3.5])  # below 0 -> 0, beyond range -> max_range


def test_dropped_beams_read_max_range_with_the_given_probability():
    p, gen = 0.3, torch.Generator().manual_seed(1)
    w = _world(2.0, 3.5, dropout=p)  # no wall is 3.5 m away: a max_range reading is a dropped beam
    pose, half = _at_origin()
    uniform = torch.rand(ROWS, 1, BEAMS, generator=gen)
    scan = w.scan(pose, half, 1, None, None, uniform)
    dropped = scan == 3.5
    assert torch.equal(dropped, uniform < p)
    assert float(dropped.float().mean()) == pytest.approx(p, abs=0.01)  # std err 0.003
    clean = _world(2.0, 3.5).scan(pose, half, 1)
    assert torch.equal(scan[~dropped], clean[~dropped])  # the other beams are untouched, bit for bit


def test_missing_draws_are_refused():
    with pytest.raises(ValueError, match="normal"):
        corrupt_ranges(torch.ones(3), 3.5, noise_std=0.1)
    with pytest.raises(ValueError, match="uniform"):
        corrupt_ranges(torch.ones(3), 3.5, dropout=0.1)
