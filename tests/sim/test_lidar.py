"""LIDAR: hand-computed readings, and the vectorised ray caster against a shapely plain-loop reference."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
import torch

from navrl.sim.geometry import box_corners, square_half
from navrl.sim.layouts import Arena, Obstacles
from navrl.sim.lidar import beam_angles, lidar_scan
from navrl.sim.world import World

PI = math.pi
F64 = torch.float64
MAX_RANGE = 3.5
N_BEAMS = 360


def world(arena_half: float = 10.0, obstacles: Obstacles | None = None, **kw) -> World:
    obstacles = Obstacles.empty(dtype=kw.get("dtype", torch.float32)) if obstacles is None else obstacles
    kw.setdefault("n_beams", N_BEAMS)
    kw.setdefault("max_range", MAX_RANGE)
    return World(Arena(arena_half, obstacles), **kw)


def scan_one(pose, half_size, n_sensors=1, **kw) -> torch.Tensor:
    """Scan of a single env: pose [N, 3], half_size [N] -> [K, n_beams]."""
    w = world(**kw)
    dtype = kw.get("dtype", torch.float32)
    p = torch.tensor(pose, dtype=dtype)[None]
    h = torch.tensor(half_size, dtype=dtype)[None]
    return w.scan(p, h, n_sensors)[0]


def direct_scan(pose, centers, angles, halves, arena_half=10.0, max_range=MAX_RANGE, n_beams=N_BEAMS):
    """lidar_scan of one sensor at pose [3] against explicit boxes (float64) -> [n_beams]."""
    a = beam_angles(n_beams, dtype=F64)
    return lidar_scan(
        torch.tensor(pose, dtype=F64)[None],
        torch.tensor(centers, dtype=F64).reshape(1, -1, 2),
        torch.tensor(angles, dtype=F64).reshape(1, -1),
        torch.tensor(halves, dtype=F64).reshape(1, -1, 2),
        torch.cos(a),
        torch.sin(a),
        arena_half,
        max_range,
    )[0]


# ------------------------------------------------------------------------------------------- hand cases


def test_beam_angles_are_two_pi_i_over_n():
    for n in (4, 7, 360):
        a = beam_angles(n, dtype=F64)
        assert a.shape == (n,)
        torch.testing.assert_close(a, torch.arange(n, dtype=F64) * 2 * PI / n)
    assert beam_angles(360).dtype == torch.float32


def test_square_ahead_reads_distance_to_near_face():
    s = scan_one([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0]], [0.1, 0.2])
    assert s.shape == (1, N_BEAMS)
    assert s[0, 0].item() == pytest.approx(1.8, abs=1e-5)
    # Beams 1 and 359 (+-1 deg) still hit the face x = 1.8.
    assert s[0, 1].item() == pytest.approx(1.8 / math.cos(math.radians(1)), abs=1e-5)
    assert s[0, 359].item() == pytest.approx(1.8 / math.cos(math.radians(1)), abs=1e-5)
    # Beam 90 points +y: nothing within range.
    assert s[0, 90].item() == pytest.approx(MAX_RANGE, abs=1e-6)
    assert s[0, 180].item() == pytest.approx(MAX_RANGE, abs=1e-6)
    assert s[0, 270].item() == pytest.approx(MAX_RANGE, abs=1e-6)
    # The square subtends atan(0.2 / 1.8) = 6.34 deg either side: beam 6 hits, beam 7 misses.
    assert s[0, 6].item() < MAX_RANGE
    assert s[0, 7].item() == pytest.approx(MAX_RANGE, abs=1e-6)


def test_square_rotated_45_reads_distance_to_corner():
    s = scan_one([[0.0, 0.0, 0.0], [2.0, 0.0, PI / 4]], [0.1, 0.2])
    assert s[0, 0].item() == pytest.approx(2.0 - 0.2 * math.sqrt(2.0), abs=1e-5)
    # Off-axis beams hit the slanted faces farther away than the corner.
    assert s[0, 1].item() > s[0, 0].item()
    assert s[0, 359].item() == pytest.approx(s[0, 1].item(), abs=1e-5)


def test_heading_rotates_the_beams():
    # Heading pi/2: beam 0 points +y, beam 90 points -x, beam 270 points +x.
    pose = [[0.0, 0.0, PI / 2], [0.0, 2.0, 0.0], [-1.0, 0.0, 0.0]]
    s = scan_one(pose, [0.1, 0.2, 0.1])
    assert s[0, 0].item() == pytest.approx(1.8, abs=1e-5)
    assert s[0, 90].item() == pytest.approx(0.9, abs=1e-5)
    assert s[0, 270].item() == pytest.approx(MAX_RANGE, abs=1e-6)
    assert s[0, 180].item() == pytest.approx(MAX_RANGE, abs=1e-6)


@pytest.mark.parametrize("theta", [0.0, 0.3, -2.0, PI])
@pytest.mark.parametrize("i", [0, 1, 45, 90, 179, 200, 359])
def test_beam_i_points_at_theta_plus_two_pi_i_over_n(theta, i):
    # A tiny box 2 m away in direction theta + 2 pi i / n is seen by beam i only.
    phi = theta + 2 * PI * i / N_BEAMS
    box = [2.0 * math.cos(phi), 2.0 * math.sin(phi), phi]
    s = scan_one([[0.0, 0.0, theta], box], [0.1, 0.01])[0]
    assert int(s.argmin()) == i
    assert s[i].item() == pytest.approx(1.99, abs=1e-4)
    hit = s < MAX_RANGE
    assert int(hit.sum()) == 1


def test_walls_near_and_clipped():
    s = scan_one([[9.0, 0.0, 0.0]], [0.2])[0]
    assert s[0].item() == pytest.approx(1.0, abs=1e-5)
    assert s[180].item() == pytest.approx(MAX_RANGE, abs=1e-6)  # 19 m, clipped
    assert s[90].item() == pytest.approx(MAX_RANGE, abs=1e-6)  # 10 m, clipped
    assert s[45].item() == pytest.approx(math.sqrt(2.0), abs=1e-5)
    # Beam 60 hits x = 10 at 1 / cos(60 deg) = 2.
    assert s[60].item() == pytest.approx(2.0, abs=1e-5)


def test_walls_unclipped_with_long_range():
    s = scan_one([[9.0, 0.0, 0.0]], [0.2], max_range=30.0, dtype=F64)[0]
    assert s[0].item() == pytest.approx(1.0, abs=1e-9)
    assert s[180].item() == pytest.approx(19.0, abs=1e-9)
    assert s[90].item() == pytest.approx(10.0, abs=1e-9)
    assert s[270].item() == pytest.approx(10.0, abs=1e-9)
    assert s[135].item() == pytest.approx(10.0 * math.sqrt(2.0), abs=1e-9)
    # A sensor facing -y: beam 0 hits y = -10, beam 180 hits y = +10.
    s = scan_one([[0.0, -7.0, -PI / 2]], [0.2], max_range=30.0, dtype=F64)[0]
    assert s[0].item() == pytest.approx(3.0, abs=1e-9)
    assert s[180].item() == pytest.approx(17.0, abs=1e-9)


def test_own_body_is_not_seen():
    # A lone agent with a big body: every beam reads max range (the walls are 10 m away).
    s = scan_one([[0.0, 0.0, 0.7]], [0.5])[0]
    torch.testing.assert_close(s, torch.full((N_BEAMS,), MAX_RANGE))
    # The same box given explicitly to lidar_scan is seen (the sensor is inside it -> 0).
    s = direct_scan([0.0, 0.0, 0.7], [[0.0, 0.0]], [0.7], [[0.5, 0.5]])
    torch.testing.assert_close(s, torch.zeros(N_BEAMS, dtype=F64))


def test_each_sensor_excludes_only_itself():
    # Three agents on the x axis; each sees its neighbours but not itself.
    pose = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [-1.5, 0.0, 0.0]]
    s = scan_one(pose, [0.2, 0.1, 0.3], n_sensors=3)
    assert s.shape == (3, N_BEAMS)
    assert s[0, 0].item() == pytest.approx(0.9, abs=1e-5)
    assert s[0, 180].item() == pytest.approx(1.2, abs=1e-5)
    assert s[1, 180].item() == pytest.approx(0.8, abs=1e-5)  # agent 0's face at x = 0.2
    assert s[1, 0].item() == pytest.approx(MAX_RANGE, abs=1e-6)
    assert s[2, 0].item() == pytest.approx(1.3, abs=1e-5)  # agent 0's face at x = -0.2
    # Only the first n_sensors agents sense.
    s1 = scan_one(pose, [0.2, 0.1, 0.3], n_sensors=1)
    torch.testing.assert_close(s1, s[:1])


def test_max_range_clipping():
    s = scan_one([[0.0, 0.0, 0.0], [5.0, 0.0, 0.0]], [0.1, 0.2])[0]
    assert s[0].item() == pytest.approx(MAX_RANGE, abs=1e-6)  # 4.8 m away
    s = scan_one([[0.0, 0.0, 0.0], [1.7, 0.0, 0.0]], [0.1, 0.2], max_range=1.0)[0]
    assert s[0].item() == pytest.approx(1.0, abs=1e-6)  # 1.5 m away, clipped to 1.0
    assert float(s.max()) <= 1.0
    s = scan_one([[0.0, 0.0, 0.0], [1.7, 0.0, 0.0]], [0.1, 0.2], max_range=2.0)[0]
    assert s[0].item() == pytest.approx(1.5, abs=1e-5)


def test_sensor_inside_a_box_reads_zero():
    # Agent 0 centred inside agent 1's big square: every beam reads 0.
    s = scan_one([[0.1, -0.1, 0.3], [0.0, 0.0, 1.0]], [0.05, 1.0])[0]
    torch.testing.assert_close(s, torch.zeros(N_BEAMS))
    # Inside an obstacle too.
    obs = Obstacles(torch.tensor([[3.0, 3.0]]), torch.tensor([0.4]), torch.tensor([[1.0, 0.5]]))
    s = scan_one([[3.2, 3.1, -1.0]], [0.1], obstacles=obs)[0]
    torch.testing.assert_close(s, torch.zeros(N_BEAMS))


def test_obstacle_hand_case():
    # A wall-like obstacle: centre (2, 0), half extents (3, 0.25), rotated 90 deg: |x - 2| <= 0.25, |y| <= 3.
    obs = Obstacles(
        torch.tensor([[2.0, 0.0]], dtype=F64),
        torch.tensor([PI / 2], dtype=F64),
        torch.tensor([[3.0, 0.25]], dtype=F64),
    )
    s = scan_one([[0.0, 0.0, 0.0]], [0.1], obstacles=obs, dtype=F64)[0]
    assert s[0].item() == pytest.approx(1.75, abs=1e-9)
    assert s[45].item() == pytest.approx(1.75 * math.sqrt(2.0), abs=1e-9)
    assert s[180].item() == pytest.approx(MAX_RANGE, abs=1e-12)


def test_no_boxes_sees_only_walls():
    a = beam_angles(8, dtype=F64)
    pose = torch.tensor([[[1.0, 2.0, 0.0], [0.0, 0.0, PI / 2]]], dtype=F64)  # [B=1, K=2, 3]
    empty = torch.zeros(1, 2, 0, 2, dtype=F64)
    s = lidar_scan(pose, empty, torch.zeros(1, 2, 0, dtype=F64), empty, torch.cos(a), torch.sin(a), 3.0, 5.0)
    assert s.shape == (1, 2, 8)
    torch.testing.assert_close(s[0, 0, [0, 2, 4, 6]], torch.tensor([2.0, 1.0, 4.0, 5.0], dtype=F64))
    torch.testing.assert_close(s[0, 1, [0, 2, 4, 6]], torch.tensor([3.0, 3.0, 3.0, 3.0], dtype=F64))


def test_scan_extra_batch_dims_and_dtype():
    gen = torch.Generator().manual_seed(5)
    w = world(n_beams=16)
    pose = torch.rand(2, 3, 4, 3, generator=gen) * 6 - 3
    half = torch.rand(2, 3, 4, generator=gen) * 0.3 + 0.1
    s = w.scan(pose, half, 2)
    assert s.shape == (2, 3, 2, 16)
    assert s.dtype == torch.float32
    flat = w.scan(pose.reshape(6, 4, 3), half.reshape(6, 4), 2)
    torch.testing.assert_close(s.reshape(6, 2, 16), flat)
    assert bool((s >= 0).all()) and bool((s <= MAX_RANGE).all())


def test_unbatched_scan():
    obs = Obstacles(torch.tensor([[2.0, 2.0]]), torch.tensor([0.0]), torch.tensor([[0.5, 0.5]]))
    w = world(obstacles=obs, n_beams=8)
    pose = torch.tensor([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [2.0, 1.6, 0.0]])
    s = w.scan(pose, torch.tensor([0.1, 0.2, 0.2]), 2)  # no batch dims: [N, 3] -> [K, R]
    assert s.shape == (2, 8)
    assert s[0, 0].item() == pytest.approx(1.8, abs=1e-5)
    assert s[0, 1].item() == pytest.approx(1.5 * math.sqrt(2.0), abs=1e-5)  # obstacle corner (1.5, 1.5)
    assert s[1, 2].item() == pytest.approx(1.4, abs=1e-5)  # agent 2 (face y = 1.4) before the obstacle
    assert s[1, 4].item() == pytest.approx(1.9, abs=1e-5)  # agent 0's face x = 0.1


@pytest.mark.parametrize("dtype", [torch.float32, F64])
@pytest.mark.parametrize("face", ["y", "x"])
def test_grazing_beam_is_mirror_symmetric(dtype, face):
    # Sensor centre on the line of a face of the box at (2, 0) (half 0.2), beam 0 running along the face.
    if face == "y":  # heading 0 along y = +-0.2: the faces y = +-0.2 start 1.8 m ahead
        a, b = [0.0, 0.2, 0.0], [0.0, -0.2, 0.0]
    else:  # heading pi/2 along x = 1.8 / 2.2 from y = -2: the face y = -0.2 is 1.8 m ahead
        a, b = [1.8, -2.0, PI / 2], [2.2, -2.0, PI / 2]
    first = scan_one([a, [2.0, 0.0, 0.0]], [0.1, 0.2], dtype=dtype)[0, 0].item()
    second = scan_one([b, [2.0, 0.0, 0.0]], [0.1, 0.2], dtype=dtype)[0, 0].item()
    assert first == pytest.approx(second, abs=1e-5)
    assert first == pytest.approx(1.8, abs=1e-5)  # touching counts, as for collisions


# ----------------------------------------------------------------------- shapely plain-loop reference


def reference_scan(pose, corners, arena_half, max_range, n_beams):
    """Shapely ray casting for one env: pose [K, 3], corners [K, J, 4, 2] of the boxes each sensor
    sees (numpy float64) -> [K, n_beams]: nearest intersection of a max_range LineString per beam."""
    k = pose.shape[0]
    ang = pose[:, 2:3] + 2 * np.pi * np.arange(n_beams) / n_beams
    start = np.broadcast_to(pose[:, None, :2], (k, n_beams, 2))
    end = start + max_range * np.stack((np.cos(ang), np.sin(ang)), -1)
    rays = shapely.linestrings(np.stack((start, end), -2))  # [K, R]
    origin = shapely.points(pose[:, :2])[:, None]  # [K, 1]
    h = arena_half
    ring = shapely.LinearRing([(h, h), (-h, h), (-h, -h), (h, -h)])
    out = np.full((k, n_beams), max_range)
    out = np.fmin(out, shapely.distance(origin, shapely.intersection(rays, ring)))  # nan: no hit
    for j in range(corners.shape[1]):
        polys = shapely.polygons(corners[:, j])[:, None]  # [K, 1]
        out = np.fmin(out, shapely.distance(origin, shapely.intersection(rays, polys)))
    return out


def reference_world_scan(w: World, pose, half_size, n_sensors):
    """Plain loop over envs and sensors building each sensor's list of other boxes."""
    b, n = half_size.shape
    obs = w.arena.obstacles
    n_beams = w.beam_cos.shape[0]
    out = np.zeros((b, n_sensors, n_beams))
    all_corners = box_corners(pose[..., :2], pose[..., 2], square_half(half_size)).double().numpy()
    obs_corners = box_corners(obs.center, obs.angle, obs.half).double().numpy()  # [O, 4, 2]
    p = pose.double().numpy()
    for e in range(b):
        for k in range(n_sensors):
            others = [all_corners[e, j] for j in range(n) if j != k] + list(obs_corners)
            corners = np.stack(others)[None] if others else np.zeros((1, 0, 4, 2))
            out[e, k] = reference_scan(p[e, k : k + 1], corners, w.arena.half, w.max_range, n_beams)[0]
    return out


def random_agents(gen, b, n, spread, dtype):
    xy = (torch.rand(b, n, 2, generator=gen, dtype=F64) * 2 - 1) * spread
    th = (torch.rand(b, n, 1, generator=gen, dtype=F64) * 2 - 1) * PI
    half = torch.rand(b, n, generator=gen, dtype=F64) * 0.4 + 0.1
    return torch.cat((xy, th), -1).to(dtype), half.to(dtype)


@pytest.mark.parametrize("dtype", [F64, torch.float32])
def test_vectorised_scan_matches_shapely_random_layouts(dtype):
    gen = torch.Generator().manual_seed(0)
    w = world(arena_half=3.0, dtype=dtype)  # small arena: walls are often within range
    pose, half = random_agents(gen, 20, 4, 2.8, dtype)
    got = w.scan(pose, half, 4)
    assert got.shape == (20, 4, N_BEAMS)
    ref = reference_world_scan(w, pose, half, 4)
    # Sanity of the reference itself: the cases cover hits on agents, walls, and empty beams.
    assert (ref < MAX_RANGE - 1e-6).mean() > 0.3
    assert (ref > MAX_RANGE - 1e-6).mean() > 0.05
    err = np.abs(got.double().numpy() - ref)
    assert err.max() < 1e-4, f"max error {err.max()} at {np.unravel_index(err.argmax(), err.shape)}"


def test_vectorised_scan_matches_shapely_with_obstacles():
    gen = torch.Generator().manual_seed(1)
    obs = Obstacles(
        torch.tensor([[2.0, 2.0], [-2.5, 0.5], [0.0, -3.0], [3.5, -1.0]], dtype=F64),
        torch.tensor([0.3, -1.1, 0.0, PI / 4], dtype=F64),
        torch.tensor([[0.5, 0.3], [1.5, 0.2], [0.4, 0.4], [0.2, 1.0]], dtype=F64),
    )
    w = world(arena_half=5.0, obstacles=obs, dtype=F64)
    pose, half = random_agents(gen, 10, 3, 4.5, F64)
    got = w.scan(pose, half, 2)  # only the first two agents sense; all three are seen
    assert got.shape == (10, 2, N_BEAMS)
    ref = reference_world_scan(w, pose, half, 2)
    err = np.abs(got.numpy() - ref)
    assert err.max() < 1e-4, f"max error {err.max()} at {np.unravel_index(err.argmax(), err.shape)}"
    # The obstacles do show up: removing them changes some readings.
    bare = world(arena_half=5.0, dtype=F64).scan(pose, half, 2)
    assert bool((bare - got > 0.1).any())


# ------------------------------------------------------------------------------------------ compiled


def test_world_scan_equals_lidar_scan_on_others():
    # World.scan builds each sensor's "every other agent" box set; the compiled path is checked
    # end to end in tests/game (compiled step vs eager step).
    gen = torch.Generator().manual_seed(2)
    pose, half = random_agents(gen, 4, 3, 2.5, torch.float32)
    w = world(arena_half=3.0, n_beams=32)
    others = torch.tensor([[1, 2], [0, 2], [0, 1]])
    args = (
        pose,
        pose[:, others, :2],
        pose[:, others, 2],
        half[:, others, None].expand(-1, -1, -1, 2),
        w.beam_cos,
        w.beam_sin,
        3.0,
        MAX_RANGE,
    )
    torch.testing.assert_close(lidar_scan(*args), w.scan(pose, half, 3))
