"""Property-based tests of the simulator (hypothesis): random layouts, sizes, headings and actions.

Each property runs a few dozen derandomised examples in the default suite (reproducible in CI);
``HYPOTHESIS_PROFILE=thorough`` runs thousands (``pytest tests/sim/test_properties.py`` with that
variable set; see docs/reliability.md).
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
import shapely
import torch
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from navrl.sim.geometry import box_corners, square_half
from navrl.sim.layouts import (
    AdversarialLayout,
    Arena,
    LayoutError,
    Obstacles,
    placement_violations,
    sample_adversarial,
    sample_random,
)
from navrl.sim.world import World
from tests.conftest import make_env, place
from tests.sim.test_lidar import reference_world_scan

F64 = torch.float64
# Readings within this of the shapely reference (m): float64 slab test vs shapely intersections.
REFERENCE_TOL = 1e-6
# Beams passing this close to a box corner or face end graze it: a 1e-12 rounding decides hit or
# miss there, in either implementation, so they are left out of the exact comparison.
GRAZE = 1e-7

settings.register_profile(
    "default", max_examples=30, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile(
    "thorough", max_examples=2000, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))

# Headings: any finite angle, with the axis-aligned ones (exactly parallel beams) over-represented.
AXIS_HEADINGS = [0.0, math.pi / 2, -math.pi / 2, math.pi, -math.pi, 2 * math.pi, 1e4 * math.pi]
headings = st.one_of(st.sampled_from(AXIS_HEADINGS), st.floats(-1e4, 1e4))


@st.composite
def layouts(draw, inside: float = 1.2, dtype=torch.float32):
    """(world, pose [1, N, 3], half_size [1, N], n_sensors): agents anywhere within ``inside``
    times the arena half side (beyond the walls when > 1), on wall lines and corners too."""
    arena_half = draw(st.floats(0.5, 12.0))
    n = draw(st.integers(1, 5))
    edge = [0.0, arena_half, -arena_half, 0.5 * arena_half]
    coord = st.one_of(st.sampled_from(edge), st.floats(-inside * arena_half, inside * arena_half))
    if inside < 1:
        coord = st.floats(-inside * arena_half, inside * arena_half)
    xy = draw(st.lists(st.tuples(coord, coord), min_size=n, max_size=n))
    th = draw(st.lists(headings, min_size=n, max_size=n))
    half = draw(st.lists(st.floats(0.01, 1.5), min_size=n, max_size=n))
    n_obs = draw(st.integers(0, 3))
    ocoord = st.floats(-arena_half, arena_half)
    obstacles = Obstacles(
        torch.tensor(
            draw(st.lists(st.tuples(ocoord, ocoord), min_size=n_obs, max_size=n_obs)), dtype=dtype
        ).reshape(n_obs, 2),
        torch.tensor(draw(st.lists(headings, min_size=n_obs, max_size=n_obs)), dtype=dtype).reshape(n_obs),
        torch.tensor(
            draw(
                st.lists(
                    st.tuples(st.floats(0.01, 3.0), st.floats(0.01, 3.0)), min_size=n_obs, max_size=n_obs
                )
            ),
            dtype=dtype,
        ).reshape(n_obs, 2),
    )
    n_beams = draw(st.sampled_from([1, 3, 4, 8, 90, 360]))
    max_range = draw(st.floats(0.1, 30.0))
    world = World(Arena(arena_half, obstacles), n_beams, max_range, dtype=dtype)
    pose = torch.tensor([[x, y, t] for (x, y), t in zip(xy, th)], dtype=dtype)[None]
    return world, pose, torch.tensor(half, dtype=dtype)[None], draw(st.integers(1, n))


@given(layouts(), st.data())
def test_scans_are_finite_and_within_zero_and_max_range(layout, data):
    world, pose, half, k = layout
    present = torch.tensor(data.draw(st.lists(st.booleans(), min_size=pose.shape[1], max_size=pose.shape[1])))
    for mask in (None, present[None]):
        scan = world.scan(pose, half, k, mask)
        assert scan.shape == (1, k, world.beam_cos.shape[0])
        assert bool(torch.isfinite(scan).all()), scan
        assert bool((scan >= 0).all()) and bool((scan <= world.max_range).all())


def test_sensor_on_a_wall_line_reads_finite_along_the_wall():
    # Heading -pi/2 on the wall y = +h made beam 1 (exactly along the wall) compute (h - y) / 0 =
    # 0 / 0 = NaN (found writing the property above). Touching counts: the wall reads 0 m there.
    world = World(Arena(10.0, Obstacles.empty()), 4, 3.5)
    scan = world.scan(torch.tensor([[[0.0, 10.0, -math.pi / 2]]]), torch.tensor([[0.1]]), 1)
    assert bool(torch.isfinite(scan).all())
    assert scan[0, 0].tolist() == pytest.approx([3.5, 0.0, 0.0, 0.0])


def _grazing(world: World, pose: torch.Tensor, half: torch.Tensor, k: int) -> np.ndarray:
    """bool [K, R]: beams whose ray passes within GRAZE of a box corner (tangent hits), and every
    beam of a sensor within GRAZE of a box face."""
    obs = world.arena.obstacles
    corners = [box_corners(pose[0, :, :2], pose[0, :, 2], square_half(half[0])).reshape(-1, 2)]
    if obs.count:
        corners.append(box_corners(obs.center, obs.angle, obs.half).reshape(-1, 2))
    h = world.arena.half
    corners.append(torch.tensor([[h, h], [-h, h], [-h, -h], [h, -h]], dtype=pose.dtype))
    pts = shapely.points(torch.cat(corners).double().numpy())
    r = world.beam_cos.shape[0]
    ang = pose[0, :k, 2:3].double().numpy() + 2 * np.pi * np.arange(r) / r
    start = np.broadcast_to(pose[0, :k, None, :2].double().numpy(), (k, r, 2))
    end = start + world.max_range * np.stack((np.cos(ang), np.sin(ang)), -1)
    rays = shapely.linestrings(np.stack((start, end), -2))
    grazing = (shapely.distance(rays[..., None], pts) < GRAZE).any(-1)
    # A sensor on a face (within GRAZE) reads 0 on every beam (touching counts); shapely's
    # intersections lose such a sensor (found at 2e-299 m inside an obstacle's face).
    flat = torch.cat(corners[:-1]).reshape(-1, 4, 2).double().numpy()
    faces = shapely.boundary(shapely.polygons(flat))
    origin = shapely.points(pose[0, :k, :2].double().numpy())
    on_face = (shapely.distance(origin[:, None], faces[None, :]) < GRAZE).any(-1)
    return grazing | on_face[:, None]


@given(layouts(inside=0.95, dtype=F64))
def test_scans_equal_the_shapely_reference(layout):
    world, pose, half, k = layout
    got = world.scan(pose, half, k)[0].numpy()
    ref = reference_world_scan(world, pose, half, k)[0]
    err = np.where(_grazing(world, pose, half, k), 0.0, np.abs(got - ref))
    obs = world.arena.obstacles
    where = f"arena half {world.arena.half}, max_range {world.max_range}, obstacles {obs.center.tolist()}"
    where += f" {obs.angle.tolist()} {obs.half.tolist()}; got {got.tolist()} vs {ref.tolist()}"
    assert err.max() < REFERENCE_TOL, (
        f"max error {err.max()} at {np.unravel_index(err.argmax(), err.shape)}; {where}"
    )


@given(layouts(), st.data())
def test_collision_matrix_is_symmetric_and_matches_shapely(layout, data):
    world, pose, half, _ = layout
    n = pose.shape[1]
    present = torch.tensor(data.draw(st.lists(st.booleans(), min_size=n, max_size=n)))[None]
    contacts = world.contacts(pose, half, present)
    pair = contacts.agents[0]
    assert torch.equal(pair, pair.T)
    assert not bool(pair.diagonal().any())
    assert not bool(pair[~present[0]].any()) and not bool(contacts.static[0][~present[0]].any())
    # Relabelling the agents relabels the matrix.
    perm = torch.randperm(n, generator=torch.Generator().manual_seed(n))
    again = world.contacts(pose[:, perm], half[:, perm], present[:, perm]).agents[0]
    assert torch.equal(again, pair[perm][:, perm])
    # Clear-cut pairs (apart or overlapping by more than the grazing margin) agree with shapely.
    polys = shapely.polygons(
        box_corners(pose[0, :, :2], pose[0, :, 2], square_half(half[0])).double().numpy()
    )
    gap = shapely.distance(polys[:, None], polys[None, :])
    depth = shapely.area(shapely.intersection(polys[:, None], polys[None, :]))
    both = (present[0, :, None] & present[0, None, :]).numpy() & ~np.eye(n, dtype=bool)
    clear = (gap > 1e-4) | (depth > 1e-6)
    assert np.array_equal(pair.numpy()[clear & both], (depth > 0)[clear & both])


@st.composite
def sampler_setups(draw):
    """Arena, obstacles, agent count and sizes for the layout samplers (many do not fit)."""
    arena_half = draw(st.floats(2.0, 12.0))
    n_obs = draw(st.integers(0, 3))
    c = st.floats(-arena_half, arena_half)
    obs = Obstacles(
        torch.tensor(draw(st.lists(st.tuples(c, c), min_size=n_obs, max_size=n_obs))).reshape(n_obs, 2),
        torch.tensor(draw(st.lists(headings, min_size=n_obs, max_size=n_obs))).reshape(n_obs),
        torch.tensor(
            draw(
                st.lists(
                    st.tuples(st.floats(0.05, 2.0), st.floats(0.05, 2.0)), min_size=n_obs, max_size=n_obs
                )
            )
        ).reshape(n_obs, 2),
    )
    n = draw(st.integers(2, 6))
    half = torch.tensor(draw(st.lists(st.floats(0.05, 0.6), min_size=n, max_size=n)))
    return Arena(arena_half, obs), half.expand(8, n).clone(), draw(st.integers(0, 2**31 - 1))


@settings(max_examples=25)
@given(sampler_setups(), st.sampled_from(["adversarial", "random"]))
def test_sampled_layouts_are_clear_or_raise_layout_error(setup, kind):
    arena, half, seed = setup
    gen = torch.Generator().manual_seed(seed)
    mask = torch.ones(half.shape[0], dtype=torch.bool)
    margin = min(1.0, arena.half / 2)
    try:
        if kind == "adversarial":
            params = AdversarialLayout(goal_distance=(1.0, arena.half), wall_margin=margin)
            paradigm = torch.arange(half.shape[0]) % 3
            pose, goal = sample_adversarial(gen, paradigm, half, arena, params, mask)
        else:
            pose, goal = sample_random(gen, half, arena, (1.0, arena.half), margin, 0.3, mask)
    except LayoutError as err:
        assert "could not place agents" in str(err)
        return
    assert bool(torch.isfinite(pose).all()) and bool(torch.isfinite(goal).all())
    assert not bool(placement_violations(pose, half, goal, arena, 0.3, margin).any())
    contacts = World(arena, 8, 3.5).contacts(pose, half)
    assert not bool(contacts.agents.any()) and not bool(contacts.static.any())


# ------------------------------------------------------------------------------------------- the game

# Commands beyond the action box in both directions, infinities included (NaN raises: see below).
EXTREME = [0.0, 1.0, -1.0, 1e-30, 1e3, -1e3, 1e30, -1e30, math.inf, -math.inf]
commands = st.one_of(st.sampled_from(EXTREME), st.floats(-50.0, 50.0))
_ENVS: dict[str, object] = {}
OBSTACLES = [{"x": 3.0, "y": 0.0, "half_x": 0.3, "half_y": 2.0, "angle": 0.4}, {"x": -5.0, "y": 5.0}]


def game(name: str):
    """One small env per scenario, built once (hypothesis examples reuse it)."""
    if name not in _ENVS:
        kw = {"env.arena.obstacles": OBSTACLES} if name == "mixed" else {}
        _ENVS[name] = make_env(name, num_envs=4, seed=0, **kw)
    return _ENVS[name]


def _footprints(pose: torch.Tensor, half: torch.Tensor) -> np.ndarray:
    return shapely.polygons(box_corners(pose[..., :2], pose[..., 2], square_half(half)).double().numpy())


def _clear(env, pose: torch.Tensor, half: torch.Tensor) -> np.ndarray:
    """bool [B, N]: footprints strictly inside the walls and apart from every obstacle (shapely)."""
    h = env.world.arena.half
    room = shapely.box(-h, -h, h, h)
    feet = _footprints(pose, half)
    inside = shapely.contains_properly(room, feet)
    obs = env.world.arena.obstacles
    if obs.count:
        boxes = shapely.polygons(box_corners(obs.center, obs.angle, obs.half).double().numpy())
        inside &= ~shapely.intersects(feet[..., None], boxes).any(-1)
    return inside


@settings(max_examples=20)
@given(
    st.sampled_from(["mixed", "random"]),
    st.integers(0, 2**31 - 1),
    st.floats(0.0, 1.0),
    st.lists(st.tuples(commands, commands), min_size=1, max_size=5),
)
def test_game_steps_stay_finite_bounded_and_out_of_walls(scenario, seed, tau, actions):
    env = game(scenario)
    env.set_seed(seed)
    if env.n_adversaries:
        env.set_tau(tau)
    td = env.reset()
    k, m = env.n_navigators, env.n_adversaries
    for i, (v, w) in enumerate(actions):
        before = td["state", "pose"].clone()
        td["navigator", "action"] = torch.tensor([v, w]).expand(4, k, 2).clone()
        if m:
            td["adversary", "action"] = torch.tensor([w, v]).expand(4, m, 2).clone()
        stepped, td = env.step_and_maybe_reset(td)
        nxt = stepped["next"]
        for key, value in nxt.items(include_nested=True, leaves_only=True):
            if value.is_floating_point():
                assert bool(torch.isfinite(value).all()), (key, i)
        lidar = nxt["navigator", "observation", "lidar"]
        assert bool((lidar >= 0).all()) and bool((lidar <= env.cfg.env.lidar.max_range).all())
        # No command moves an agent further than its speed limit allows in one step.
        step = (nxt["state", "pose"][..., :2] - before[..., :2]).norm(dim=-1)
        lim = env.cfg.env.limits
        v_adv = env.cfg.env.aggressiveness.max_speed[1]
        assert bool((step[:, :k] <= lim.navigator_v_max * env.cfg.env.dt + 1e-5).all())
        assert bool((step[:, k:] <= v_adv * env.cfg.env.dt + 1e-5).all())
        # Whoever ends a step touching a wall or an obstacle is flagged: a navigator collides (its
        # row ends), an adversary crashes (and leaves the world).
        clear = _clear(env, nxt["state", "pose"], nxt["state", "half_size"])
        collided = nxt["navigator", "info", "collided"][..., 0].numpy()
        assert not (~clear[:, :k] & ~collided).any()
        if m:
            crashed = nxt["adversary", "info", "crashed"][..., 0].numpy()
            hit = nxt["navigator", "info", "collided"][:, :1, 0].numpy()  # robot hit: contact, row ends
            assert not (~clear[:, k:] & ~crashed & ~hit).any()
        # The next step starts with every active agent of every row (reset rows included) clear.
        root_clear = _clear(env, td["state", "pose"], td["state", "half_size"])
        active = td["state", "active"].numpy()
        assert not (active & ~root_clear).any()


@settings(max_examples=20)
@given(st.floats(0.0, 0.3), headings, st.floats(0.02, 0.5), st.tuples(commands, commands))
def test_navigator_driven_into_a_wall_collides(gap, heading, half_size, action):
    # Explicit placements at every distance from the wall, any size: after a step at any command
    # the robot is either clear of the wall or flagged as collided, and never past it.
    env = game("random")
    h = env.world.arena.half
    n = env.n_agents
    x = h - half_size * math.sqrt(2.0) - gap - 1e-3  # clear at any heading before the step
    pose = torch.tensor([[x, 0.0, heading]] + [[-h / 2, -h / 2 + 2.0 * i, 0.0] for i in range(1, n)])
    goal = torch.tensor([[0.0, 0.0]] + [[-h / 2, h / 2]] * (n - 1))
    half = torch.full((n,), half_size)
    assume(bool(_clear(env, pose[None], half[None]).all()))
    td = place(env, pose[None], goal[None], half[None])
    td["navigator", "action"] = torch.tensor(action).expand(4, n, 2).clone()
    nxt = env.step(td)["next"]
    new = nxt["state", "pose"][:, 0]
    assert bool(torch.isfinite(new).all())
    assert bool((new[:, 0] < h).all())  # the centre never crosses the wall
    clear = _clear(env, nxt["state", "pose"], nxt["state", "half_size"])[:, 0]
    collided = nxt["navigator", "info", "collided"][:, 0, 0].numpy()
    assert (clear | collided).all()
    assert bool(torch.isfinite(nxt["navigator", "reward"]).all())


def test_nan_actions_are_refused_not_integrated():
    env = game("random")
    td = env.reset()
    td["navigator", "action"] = torch.full((4, env.n_navigators, 2), math.nan)
    with pytest.raises(ValueError, match="NaN in the navigator action"):
        env.step(td)
    assert bool(torch.isfinite(env.reset()["state", "pose"]).all())
