"""The culled LIDAR (each beam against the boxes it can hit) reads exactly what the dense one does."""

from __future__ import annotations

import math

import pytest
import torch
from hypothesis import given
from hypothesis import strategies as st

from navrl.config import ConfigError, EnvConfig
from navrl.config.schema import LidarConfig, validate_env
from navrl.game.toolchain import compile_blocker
from navrl.sim.layouts import Arena, Obstacles
from navrl.sim.lidar import beam_angles, beam_interval, lane_hits, lidar_scan, ray_box_distance
from navrl.sim.world import World
from tests.conftest import make_env
from tests.sim.test_properties import layouts

PI = math.pi
F64 = torch.float64


def both(pose, center, angle, half, n_beams=360, arena_half=10.0, max_range=3.5, visible=None):
    """(dense, culled) lidar_scan of the same sensors and boxes."""
    a = beam_angles(n_beams, dtype=pose.dtype)
    args = (pose, center, angle, half, torch.cos(a), torch.sin(a), arena_half, max_range, visible)
    return lidar_scan(*args), lidar_scan(*args, cull=True)


def random_boxes(gen, shape, dtype, spread=4.0):
    """Sensors [*shape, 3] and boxes [*shape, J, ...] anywhere (overlapping too), any heading."""
    *b, k, j = shape
    u = lambda *s: torch.rand(*s, generator=gen, dtype=F64).to(dtype)  # noqa: E731
    pose = torch.cat(((u(*b, k, 2) * 2 - 1) * spread, (u(*b, k, 1) * 2 - 1) * 50), -1)
    center = (u(*b, k, j, 2) * 2 - 1) * spread
    return pose, center, (u(*b, k, j) * 2 - 1) * 50, u(*b, k, j, 2) * 1.5 + 0.005


@pytest.mark.parametrize("dtype", [torch.float32, F64])
@pytest.mark.parametrize("n_beams", [1, 7, 90, 360, 1024])
@pytest.mark.parametrize("max_range", [0.3, 3.5, math.inf])
def test_culled_equals_dense_bit_for_bit_on_random_worlds(dtype, n_beams, max_range):
    gen = torch.Generator().manual_seed(n_beams)
    pose, center, angle, half = random_boxes(gen, (2, 16, 3, 7), dtype)
    visible = torch.rand(2, 16, 3, 7, generator=gen) < 0.8
    for vis in (None, visible):
        dense, culled = both(pose, center, angle, half, n_beams, 4.5, max_range, vis)
        assert torch.equal(dense, culled), (dense - culled).abs().max()
        if compile_blocker("cpu") is None:  # the compiled slab tests: the same operations, the same bits
            a = beam_angles(n_beams, dtype=dtype)
            args = (pose, center, angle, half, torch.cos(a), torch.sin(a), 4.5, max_range, vis)
            assert torch.equal(lidar_scan(*args, cull=True, compiled=True), dense)
    # The worlds do exercise hits, misses and sensors inside boxes.
    assert bool((dense == 0).any()) and bool((dense < max_range).any())


@given(layouts(), st.data())
def test_culled_world_equals_dense_world(layout, data):
    # The property suite's worlds: walls within range or not, sensors on wall lines and beyond
    # them, obstacles, huge headings, 1 to 360 beams, absent agents.
    world, pose, half, k = layout
    n = pose.shape[1]
    present = torch.tensor(data.draw(st.lists(st.booleans(), min_size=n, max_size=n)))[None]
    dense = World(world.arena, world.beam_cos.shape[0], world.max_range, cull=False)
    for mask in (None, present):
        assert torch.equal(world.scan(pose, half, k, mask), dense.scan(pose, half, k, mask))


@pytest.mark.parametrize("bearing", [PI, -PI, PI - 0.01, -PI + 0.01, 0.0])
@pytest.mark.parametrize("heading", [0.0, PI, -PI / 2, 1e3])
def test_box_behind_across_plus_minus_pi(bearing, heading):
    # A box whose interval straddles the beam index wrap (beam R-1 -> 0) or the +-pi bearing.
    pose = torch.tensor([[0.0, 0.0, heading]], dtype=F64)
    centre = 1.5 * torch.tensor([[[math.cos(heading + bearing), math.sin(heading + bearing)]]], dtype=F64)
    dense, culled = both(
        pose, centre, torch.tensor([[0.4]], dtype=F64), torch.tensor([[[0.3, 0.5]]], dtype=F64)
    )
    assert torch.equal(dense, culled)
    hit = (culled[0] < 3.5).nonzero().squeeze(-1)
    assert 20 < hit.numel() < 60
    assert bool((dense[0] < 3.5).any())


@pytest.mark.parametrize(("x", "y"), [(0.0, 0.0), (0.3, 0.2), (0.3, 0.0), (0.3, 0.2 + 1e-7), (0.305, 0.0)])
def test_sensor_inside_on_or_at_a_box_face(x, y):
    # Box half extents (0.3, 0.2) at the origin: inside reads 0 everywhere, on a face or a corner
    # as the slab test decides (touching counts), just off it within the cull's margin (all beams tested).
    pose = torch.tensor([[x, y, 0.7]], dtype=F64)
    box = (
        torch.zeros(1, 1, 2, dtype=F64),
        torch.zeros(1, 1, dtype=F64),
        torch.tensor([[[0.3, 0.2]]], dtype=F64),
    )
    dense, culled = both(pose, *box)
    assert torch.equal(dense, culled)
    if (x, y) == (0.0, 0.0):
        assert bool((culled == 0).all())


def test_rotated_long_obstacle_and_crowd_through_world():
    obs = Obstacles(
        torch.tensor([[2.0, 0.0], [-1.0, -2.0]], dtype=F64),
        torch.tensor([PI / 3, -0.2], dtype=F64),
        torch.tensor([[3.0, 0.05], [0.2, 2.5]], dtype=F64),
    )
    gen = torch.Generator().manual_seed(4)
    xy = (torch.rand(32, 12, 2, generator=gen, dtype=F64) * 2 - 1) * 4.5
    pose = torch.cat((xy, torch.rand(32, 12, 1, generator=gen, dtype=F64) * 7), -1)
    half = torch.rand(32, 12, generator=gen, dtype=F64) * 0.3 + 0.05
    culled = World(Arena(5.0, obs), 360, 3.5, dtype=F64).scan(pose, half, 12)
    dense = World(Arena(5.0, obs), 360, 3.5, dtype=F64, cull=False).scan(pose, half, 12)
    assert torch.equal(dense, culled)


def test_beam_interval_covers_the_box_and_little_more():
    # A square of half side 0.1 at distance d subtends 2 atan(0.1 / (d - 0.1)) at most (face on).
    for d in (0.5, 1.0, 3.0):
        origin = torch.tensor([[-d, 0.0]], dtype=F64)  # sensor on the box's -x axis, box heading 0
        one, zero = torch.ones(1, 1, dtype=F64), torch.zeros(1, 1, dtype=F64)
        first, count = beam_interval(origin, one, zero, torch.tensor([[0.1, 0.1]], dtype=F64), 360)
        width = math.degrees(2 * math.atan(0.11 / (d - 0.11)))  # 1 cm safety inflation
        assert count.item() <= width + 4, (d, count.item(), width)
        # Heading 0 faces the box: the interval runs across beam 0 from below.
        assert first.item() > 300 and (first.item() + count.item()) % 360 < 30
    # Within the inflation margin of a face: every beam is tested.
    _, count = beam_interval(
        torch.tensor([[-0.105, 0.0]], dtype=F64), one, zero, torch.tensor([[0.1, 0.1]]), 360
    )
    assert count.item() == 360


@pytest.mark.parametrize("dtype", [torch.float32, F64])
def test_beam_interval_holds_every_beam_that_hits(dtype):
    # 20k random (sensor, box) pairs from every side, near and far, any headings and aspect ratios:
    # each beam the dense slab test finds a hit on lies inside the pair's interval.
    gen = torch.Generator().manual_seed(11)
    u = lambda *s: torch.rand(*s, generator=gen, dtype=F64)  # noqa: E731
    n, beams = 20_000, 360
    half = (u(n, 2) * 1.5 + 0.005).to(dtype)
    origin = ((u(n, 2) * 2 - 1) * (half.to(F64) + u(n, 1) * 3.0)).to(dtype)
    dtheta = (u(n, 1) * 2 - 1) * 4 * PI
    rel_cos, rel_sin = torch.cos(dtheta).to(dtype), torch.sin(dtheta).to(dtype)
    a = beam_angles(beams, dtype=dtype)
    hit = torch.isfinite(ray_box_distance(origin, rel_cos, rel_sin, half, torch.cos(a), torch.sin(a)))
    first, count = beam_interval(origin, rel_cos, rel_sin, half, beams)
    offset = torch.remainder(torch.arange(beams) - first[:, None], beams)
    assert not bool((hit & (offset >= count[:, None])).any())
    assert bool(hit.any(-1).float().mean() > 0.9) and bool((count < beams).float().mean() > 0.5)


def test_lanes_test_each_pair_s_own_beams_once_across_the_wrap():
    # Two pairs of one sensor row: beams 358, 359, 0, 1 (the interval wraps past beam 0) and 10, 11
    # of a row starting at flat index 720; lanes laid end to end, each reading what the dense
    # slab test reads on that beam.
    a = beam_angles(360, dtype=F64)
    origin = torch.tensor([[-1.0, 0.0], [0.5, -2.0]], dtype=F64)
    half = torch.tensor([[0.2, 0.2], [0.3, 0.1]], dtype=F64)
    rel_cos, rel_sin = torch.tensor([[1.0], [0.0]], dtype=F64), torch.tensor([[0.0], [1.0]], dtype=F64)
    slab = torch.cat((origin, rel_cos, rel_sin, half), -1)
    # start: (flat index of the row's beam 0, first beam - first lane): pair 0 from lane 0 at beam
    # 358, pair 1 from lane 4 at beam 10.
    start = torch.tensor([[720, 358], [0, 10 - 4]])
    pair_of_lane = torch.tensor([0, 0, 0, 0, 1, 1])
    index, dist = lane_hits(slab, start, pair_of_lane, torch.cos(a), torch.sin(a))
    assert index.tolist() == [720 + 358, 720 + 359, 720, 721, 10, 11]
    dense = ray_box_distance(origin, rel_cos, rel_sin, half, torch.cos(a), torch.sin(a))
    assert torch.equal(dist, torch.cat((dense[0, [358, 359, 0, 1]], dense[1, [10, 11]])))
    assert bool(torch.isfinite(dist[:4]).all())  # the box straight ahead is hit around beam 0


def test_env_cull_key_selects_the_ray_caster_and_is_validated():
    assert make_env("swap6", num_envs=2).world.cull
    assert not make_env("swap6", num_envs=2, **{"env.lidar.cull": False}).world.cull
    compiled = make_env("swap6", num_envs=2).world.cull_compiled_rays
    assert compiled == (compile_blocker("cpu") is None)
    assert not make_env(
        "swap6", num_envs=2, **{"env.lidar.cull_compiled_rays": False}
    ).world.cull_compiled_rays
    with pytest.raises(ConfigError, match=r"env.lidar.cull_compiled_rays=1: allowed true or false"):
        validate_env(EnvConfig(lidar=LidarConfig(cull_compiled_rays=1)))
    with pytest.raises(ConfigError, match=r"env.lidar.cull='maybe'"):
        make_env("swap6", num_envs=2, **{"env.lidar.cull": "maybe"})
    with pytest.raises(ConfigError, match=r"env.lidar.cull=1: allowed true or false"):
        validate_env(EnvConfig(lidar=LidarConfig(cull=1)))


def _scan_choices(monkeypatch, rows: int, compiling: tuple[bool, ...], **world_kw) -> list[tuple[bool, bool]]:
    """Scans rows of 2 sensors each seeing 3 other boxes (rows x 6 pairs), once per ``compiling``
    flag (torch.compiler.is_compiling patched), and returns lidar_scan's (cull, compiled) each time."""
    import navrl.sim.world as world_module

    seen = []

    def spy(*args):
        seen.append((args[9], args[10]))  # lidar_scan's `cull`, `compiled`
        return lidar_scan(*args[:10])  # eager rays: the same readings, no compilation here

    monkeypatch.setattr(world_module, "lidar_scan", spy)
    world = World(Arena(10.0, Obstacles.empty()), 360, 3.5, cull=True, **world_kw)
    pose = torch.zeros(rows, 4, 3)
    pose[..., 0] = torch.arange(4.0) * 1.5
    half = torch.full((rows, 4), 0.2)
    for flag in compiling:
        monkeypatch.setattr(torch.compiler, "is_compiling", lambda flag=flag: flag)
        world.scan(pose, half, 2)
    return seen


@pytest.mark.parametrize(("rows", "culled"), [(1, (False, False)), (4, (True, False)), (8, (True, True))])
def test_a_scan_culls_only_from_its_min_pairs(monkeypatch, rows, culled):
    """Inside a compiled step the dense test fuses and the culled one runs eagerly, so the world
    culls there only from ``cull_compiled_min_pairs`` (sensor, box) pairs, and eagerly from
    ``cull_eager_min_pairs``."""
    choices = _scan_choices(
        monkeypatch, rows, (False, True), cull_compiled_min_pairs=48, cull_eager_min_pairs=12
    )
    assert tuple(cull for cull, _ in choices) == culled
    with pytest.raises(ConfigError, match=r"env.lidar.cull_compiled_min_pairs=-1: allowed an integer >= 0"):
        validate_env(EnvConfig(lidar=LidarConfig(cull_compiled_min_pairs=-1)))
    with pytest.raises(ConfigError, match=r"env.lidar.cull_eager_min_pairs=1.5: allowed an integer >= 0"):
        validate_env(EnvConfig(lidar=LidarConfig(cull_eager_min_pairs=1.5)))


@pytest.mark.parametrize(("rows", "compiled"), [(1, False), (4, False), (8, True)])
def test_compiled_rays_only_from_their_min_pairs(monkeypatch, rows, compiled):
    """Compiling the slab tests costs seconds per process: a scan uses them only from
    ``cull_compiled_rays_min_pairs`` (sensor, box) pairs, so that small batches never compile."""
    choices = _scan_choices(
        monkeypatch,
        rows,
        (False,),
        cull_eager_min_pairs=6,
        cull_compiled_rays=True,
        cull_compiled_rays_min_pairs=48,
    )
    assert choices == [(True, compiled)]
    assert make_env("swap6", num_envs=2).world.cull_compiled_rays_min_pairs == 2048
    bad = r"env.lidar.cull_compiled_rays_min_pairs=-2: allowed an integer >= 0"
    with pytest.raises(ConfigError, match=bad):
        validate_env(EnvConfig(lidar=LidarConfig(cull_compiled_rays_min_pairs=-2)))
