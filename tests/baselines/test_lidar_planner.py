"""The LIDAR planner: people found in a scan where they are, moving as they move, and a dodge
planned from the robot's own observation alone."""

from __future__ import annotations

import math

import pytest
import torch

from navrl.baselines import controller_config, make_controller
from navrl.baselines.lidar_tracks import past_to_current, segment_scan, track_obstacles
from navrl.config import ConfigError
from navrl.game.scripted import ScriptedAdversary
from navrl.sim.lidar import beam_angles
from tests.baselines.test_oracle import _head_on
from tests.conftest import make_env, place

MAX_RANGE = 3.5


def _scan(*arcs: tuple[int, int, float], beams: int = 360) -> torch.Tensor:
    """One scan [1, R]: max_range everywhere but the inclusive beam ranges (first, last, range m)."""
    scan = torch.full((1, beams), MAX_RANGE)
    for first, last, reading in arcs:
        idx = torch.arange(first, last + 1) % beams
        scan[0, idx] = reading
    return scan


def _point(beam: int, reading: float) -> torch.Tensor:
    angle = beam_angles(360)[beam]
    return torch.tensor([reading * math.cos(angle), reading * math.sin(angle)])


def test_one_arc_is_one_segment_with_its_centroid_and_chord():
    seg = segment_scan(_scan((10, 14, 2.0)), MAX_RANGE, segment_gap=0.3, max_segments=4)
    assert seg.present.tolist() == [[True, False, False, False]]
    expected = torch.stack([_point(b, 2.0) for b in range(10, 15)]).mean(0)
    torch.testing.assert_close(seg.centroid[0, 0], expected)
    # First to last hit: a chord of 4 degrees on a 2 m circle.
    assert seg.chord[0, 0].item() == pytest.approx(2 * 2.0 * math.sin(math.radians(4) / 2), abs=1e-5)
    assert seg.nearest[0, 0].item() == pytest.approx(2.0)
    assert set(torch.nonzero(seg.label[0] == 0).flatten().tolist()) == set(range(10, 15))


def test_an_arc_across_beam_zero_is_one_segment_and_distinct_arcs_are_two():
    seg = segment_scan(_scan((357, 362, 1.5), (90, 93, 2.5)), MAX_RANGE, segment_gap=0.3, max_segments=4)
    assert seg.present[0].sum().item() == 2
    # Nearest first: the arc round beam 0 (1.5 m), centred straight ahead.
    assert seg.nearest[0].tolist()[:2] == pytest.approx([1.5, 2.5])
    expected = torch.stack([_point(b % 360, 1.5) for b in range(357, 363)]).mean(0)
    torch.testing.assert_close(seg.centroid[0, 0], expected)


def test_a_range_jump_splits_neighbouring_beams():
    # Beams 20-23 at 1 m and 24-27 at 2 m: adjacent beams, 1 m apart radially.
    seg = segment_scan(_scan((20, 23, 1.0), (24, 27, 2.0)), MAX_RANGE, segment_gap=0.3, max_segments=4)
    assert seg.present[0].sum().item() == 2


def test_past_points_move_with_the_robot():
    # Straight on at 1 m/s for 0.2 s: what was 2 m ahead is 1.8 m ahead.
    moved = past_to_current(torch.tensor([[[2.0, 0.0]]]), torch.tensor([[1.0, 0.0]]), 0.2)
    torch.testing.assert_close(moved, torch.tensor([[[1.8, 0.0]]]))
    # Turning in place by +0.2 rad: a point straight ahead now lies 0.2 rad to the right.
    moved = past_to_current(torch.tensor([[[2.0, 0.0]]]), torch.tensor([[0.0, 1.0]]), 0.2)
    torch.testing.assert_close(moved, torch.tensor([[[2.0 * math.cos(0.2), -2.0 * math.sin(0.2)]]]))


def test_tracks_find_walking_people_where_they_are_moving_as_they_move():
    env = make_env("chasing", num_envs=1, **{"scenario.n_adversaries": 2, "scenario.tau": 1.0})
    td = place(env, [[0.0, 0.0, 0.0], [2.0, 1.0, math.pi], [-1.5, -1.0, 0.0]], [[6.0, 0.0]])
    walker = ScriptedAdversary(env.cfg.env, 1, "walker")  # straight on at v_max = 1.5 m/s
    for _ in range(3):
        td["navigator", "action"] = torch.tensor([[[0.5, 0.3]]])
        td = env.step(walker(td))["next"]
    pose = td["state", "pose"][0]
    rel = pose[1:, :2] - pose[0, :2]
    c, s = math.cos(-pose[0, 2].item()), math.sin(-pose[0, 2].item())
    truth = torch.stack((c * rel[:, 0] - s * rel[:, 1], s * rel[:, 0] + c * rel[:, 1]), -1)
    heading = pose[1:, 2] - pose[0, 2]
    true_velocity = 1.5 * torch.stack((heading.cos(), heading.sin()), -1)
    obs = td["navigator", "observation"]
    tracks = track_obstacles(
        obs["lidar"][:, 0], obs["velocity"][:, 0], env.cfg.env.dt, MAX_RANGE, segment_gap=0.3,
        max_obstacle_width=0.8, half_size=(0.05, 0.2), max_tracks=4, gate_speed=1.5,
    )  # fmt: skip
    assert tracks.present[0].sum().item() == 2
    found = tracks.position[0][tracks.present[0]]
    velocity = tracks.velocity[0][tracks.present[0]]
    for j in range(2):
        i = torch.linalg.vector_norm(found - truth[j], dim=-1).argmin()
        assert torch.linalg.vector_norm(found[i] - truth[j]).item() < 0.1
        assert torch.linalg.vector_norm(velocity[i] - true_velocity[j]).item() < 0.2
    assert not tracks.static_present.any()


def test_a_wide_segment_is_static_not_a_person():
    env = make_env("chasing", num_envs=1, **{"scenario.n_adversaries": 1})
    cfg = controller_config("lidar_planner")
    # A 1.4 m wall-like arc 1.5 m ahead (+-27 degrees).
    scan = _scan((333, 387, 1.5))[:, None].expand(1, 3, 360)
    tracks = track_obstacles(
        scan, torch.zeros(1, 2), env.cfg.env.dt, MAX_RANGE, segment_gap=cfg.segment_gap,
        max_obstacle_width=cfg.max_obstacle_width, half_size=(0.05, 0.2), max_tracks=4, gate_speed=1.5,
    )  # fmt: skip
    assert not tracks.present.any()
    assert tracks.static_present[0].sum().item() == 55


def test_the_lidar_planner_dodges_an_interceptor_from_its_observation_alone():
    assert _head_on("straight")
    assert not _head_on("lidar_planner")
    env = make_env("chasing", num_envs=2, **{"scenario.n_adversaries": 2})
    td = env.reset()
    planner = make_controller("lidar_planner", env.cfg)
    assert all(key[1] == "observation" for key in planner.in_keys)
    seen_only = td.select(*planner.in_keys)  # no ("state", ...): what a robot has
    action = planner(seen_only)["navigator", "action"]
    assert action.shape == (2, 1, 2)


def test_lidar_planner_options_are_validated():
    assert controller_config("lidar_planner", max_tracks=3).max_tracks == 3
    with pytest.raises(ConfigError, match=r"controller\.speed_bounds"):
        controller_config("lidar_planner", speed_bounds=[1.5, 1.0])
    with pytest.raises(ConfigError, match=r"controller\.segment_gap"):
        controller_config("lidar_planner", segment_gap=0.0)
    with pytest.raises(ConfigError, match=r"controller\.models"):
        controller_config("lidar_planner", models=["telepathy"])


def _guided_head_on(steps: int = 40) -> tuple[bool, bool]:
    """(collided, followed the guide at the start) for the planner filtering ``straight``'s commands
    against one interceptor crossing the robot's path (tests/baselines/test_oracle.py's case)."""
    env = make_env("chasing", num_envs=1, **{"scenario.n_adversaries": 1, "scenario.tau": 1.0})
    env.cfg.env.aggressiveness.max_speed = [0.0, 1.0]
    td = place(env, [[0.0, 0.0, 0.0], [3.0, 2.0, -math.pi / 2]], [[6.0, 0.0]])
    straight = make_controller("straight", env.cfg)
    planner = make_controller("lidar_planner", env.cfg)
    planner.bind_guide(straight)
    adversary = ScriptedAdversary(env.cfg.env, 1, "lead")
    first = None
    for _ in range(steps):
        td = adversary(planner(td))
        if first is None:
            first = torch.equal(td["navigator", "action"], straight(td.clone())["navigator", "action"])
        nxt = env.step(td)["next"]
        if bool(nxt["navigator", "info", "collided"].any()):
            return True, bool(first)
        if bool(nxt["done"].any()):
            break
        td = nxt
    return False, bool(first)


def test_a_guided_planner_keeps_its_guides_safe_commands_and_overrides_the_fatal_ones():
    assert _head_on("straight")
    collided, followed = _guided_head_on()
    assert followed  # 3.6 m off, heading the same way, straight's first command is safe
    assert not collided


def test_the_guide_option_binds_a_policy_and_names_an_unknown_one():
    from navrl.evaluation.controllers import build_controller

    env = make_env("chasing", num_envs=2, **{"scenario.n_adversaries": 2})
    planner = build_controller("lidar_planner", env.cfg, {"guide": "navrl_robust_dagger"})
    assert planner.guide is not None
    assert planner(env.reset())["navigator", "action"].shape == (2, 1, 2)
    with pytest.raises(ConfigError, match="unknown controller 'nobody'"):
        build_controller("lidar_planner", env.cfg, {"guide": "nobody"})
