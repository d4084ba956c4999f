"""The LIDAR planner: people found in a scan where they are, moving as they move, and a dodge
planned from the robot's own observation alone."""

from __future__ import annotations

import math

import pytest
import torch

from navrl.baselines import controller_config, make_controller
from navrl.baselines.lidar_tracks import past_to_current, segment_scan, track_obstacles
from navrl.baselines.oracle import rollout_costs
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


def _planner(**options):
    env = make_env("chasing", num_envs=1, **{"scenario.n_adversaries": 1})
    return make_controller("lidar_planner", env.cfg, **options), env


def test_each_person_gets_a_twin_at_its_spot_facing_the_robot():
    planner, _ = _planner()
    # The robot at the origin; one person 2 m ahead walking left (+y), one 1 m to the left walking away.
    view = {
        "pose": torch.tensor([[[0.0, 0.0, 0.0], [2.0, 0.0, math.pi / 2], [0.0, 1.0, math.pi / 2]]]),
        "velocity": torch.tensor([[[0.5, 0.0], [1.2, 0.0], [0.8, 0.0]]]),
        "half_size": torch.tensor([[0.13, 0.1, 0.2]]),
        "present": torch.tensor([[True, True, False]]),
        "v_max": torch.tensor([[1.2, 0.8]]),
        "goal": torch.tensor([[[5.0, 0.0]]]),
    }
    twins = planner._with_facing_twins(view)
    # Itself first, then the twins in the same order: same spot, size, speed and presence ...
    torch.testing.assert_close(twins["pose"][0, :3], view["pose"][0])
    torch.testing.assert_close(twins["pose"][0, 3:, :2], view["pose"][0, 1:, :2])
    torch.testing.assert_close(twins["velocity"][0, 3:], view["velocity"][0, 1:])
    assert twins["half_size"][0].tolist() == pytest.approx([0.13, 0.1, 0.2, 0.1, 0.2])
    assert twins["present"][0].tolist() == [True, True, False, True, False]
    assert twins["v_max"][0].tolist() == pytest.approx([1.2, 0.8, 1.2, 0.8])
    # ... but heading at the robot: from (2, 0) that is pi, from (0, 1) it is -pi/2.
    heading = twins["pose"][0, 3:, 2]
    torch.testing.assert_close(
        torch.stack((heading.cos(), heading.sin()), -1), torch.tensor([[-1.0, 0.0], [0.0, -1.0]])
    )
    torch.testing.assert_close(twins["goal"], view["goal"])


def _frames(*arcs_per_frame: tuple[tuple[int, int, float], ...]) -> torch.Tensor:
    """Scans [1, F, R], oldest first, each frame's arcs as in :func:`_scan`."""
    return torch.cat([_scan(*arcs) for arcs in arcs_per_frame])[None]


def test_a_standing_persons_hits_are_static_points_and_a_walking_ones_are_not():
    planner, _ = _planner()
    goal, still = torch.tensor([[5.0, 0.0]]), torch.zeros(1, 2)
    person = (0, 4, 1.5)  # a 0.1 m arc 1.5 m ahead, narrow: a person
    standing = planner.robot_frame_state(_frames((person,), (person,), (person,)), goal, still)
    assert standing["present"][0].tolist() == [True, True]  # the robot, one person
    points = standing["static"][0][standing["static_present"][0]]
    assert points.shape[0] == 5
    expected = torch.stack([_point(b, 1.5) for b in range(5)])
    torch.testing.assert_close(points[points[:, 1].argsort()], expected[expected[:, 1].argsort()])
    # The same person 0.1 m nearer than a frame ago (1 m/s towards the robot at dt 0.1 s): moving,
    # so its hits are not static; it is predicted by the models instead.
    walking = planner.robot_frame_state(_frames((person,), ((0, 4, 1.6),), (person,)), goal, still)
    assert walking["present"][0].tolist() == [True, True]
    assert not walking["static_present"].any()
    assert planner.env.dt == pytest.approx(0.1)
    speed = walking["velocity"][0, 1, 0].item()
    assert speed == pytest.approx(1.0, abs=0.1)


def _crossing_view() -> dict[str, torch.Tensor]:
    """A planner's view (robot frame): the robot at rest, a person 1 m ahead and 1 m to the left
    crossing to the right at 1.5 m/s, the goal 5 m ahead, no static points."""
    return {
        "pose": torch.tensor([[[0.0, 0.0, 0.0], [1.0, 1.0, -math.pi / 2]]]),
        "velocity": torch.tensor([[[0.0, 0.0], [1.5, 0.0]]]),
        "goal": torch.tensor([[[5.0, 0.0]]]),
        "half_size": torch.tensor([[0.13, 0.2]]),
        "present": torch.tensor([[True, True]]),
        "v_max": torch.tensor([[1.5]]),
        "static": torch.zeros(1, 1, 2),
        "static_present": torch.zeros(1, 1, dtype=torch.bool),
    }


def test_where_every_command_fails_the_worst_case_constant_velocity_picks_a_survivor():
    # A person 1 m ahead and 1 m to the left, crossing to the right at 1.5 m/s: a pursuer that fast
    # catches every command within the horizon, yet kept on its course it passes in front.
    planner, _ = _planner()
    view = _crossing_view()
    cfg = planner.cfg
    twin = planner._with_facing_twins(view)

    def cost(model, v):
        return rollout_costs(
            cfg, planner.candidates, planner.scripted, model, v["pose"], v["velocity"], v["goal"],
            v["half_size"], v["present"], v_max=v["v_max"],
        )[0]  # fmt: skip

    # A collision costs at least half of collision_cost (the last step's discount); a free command
    # at most its clearance and lost progress (a few units): a quarter tells them apart.
    fails = cfg.collision_cost / 4
    worst = torch.stack([cost(m, view if m == "constant_velocity" else twin) for m in cfg.models]).amax(0)
    nominal = cost("constant_velocity", view)
    assert bool((worst > fails).all())  # the premise: no command survives the worst case
    assert bool((nominal > fails).any()) and bool((nominal < fails).any())
    pick = (worst + cfg.nominal_weight * nominal).argmin()
    assert nominal[pick].item() < fails  # the tie-break picks a survivor of constant velocity ...
    assert nominal[worst.argmin()].item() > fails  # ... where the worst case alone picks a fatal one
    # The planner's forward combines its models the same way (its perception replaced by this view).
    from tensordict import TensorDict

    planner.robot_frame_state = lambda *_: view
    obs = {"lidar": torch.full((1, 1, 3, 360), MAX_RANGE), "goal_polar": torch.tensor([[[5.0, 0.0]]]),
           "velocity": torch.zeros(1, 1, 2)}  # fmt: skip
    td = TensorDict({"navigator": {"observation": obs}}, batch_size=[1])
    torch.testing.assert_close(planner(td)["navigator", "action"][0, 0], planner.candidates[pick])


def test_a_safe_override_keeps_the_guide_where_every_command_collides():
    # Ringed by four people 0.6 m away running at the robot at 1.5 m/s (pursuers in the worst case):
    # every command collides, so "safe" keeps the guide's; "any" takes the planner's least bad one.
    from tensordict import TensorDict
    from tensordict.nn import TensorDictModule

    env = make_env("chasing", num_envs=1, **{"scenario.n_adversaries": 1})
    straight = make_controller("straight", env.cfg)

    def ring(reading: float) -> tuple[tuple[int, int, float], ...]:
        return tuple((b, b + 4, reading) for b in (43, 133, 223, 313))

    # Closing in at 1.5 m/s (0.15 m a 0.1 s frame): at 0.6 m now.
    lidar = _frames(ring(0.9), ring(0.75), ring(0.6))[:, None]
    obs = {"lidar": lidar, "goal_polar": torch.tensor([[[5.0, 0.0]]]), "velocity": torch.zeros(1, 1, 2)}
    td = TensorDict({"navigator": {"observation": obs}}, batch_size=[1])
    # The guide turns left at full speed, into the person at +45 degrees: the earliest collision.
    into_person = TensorDictModule(
        lambda v: v.new_tensor([1.0, env.cfg.env.limits.navigator_omega_max]).expand_as(v).clone(),
        in_keys=[("navigator", "observation", "velocity")], out_keys=[("navigator", "action")],
    )  # fmt: skip
    guide = into_person(td.clone())["navigator", "action"]
    picked = {}
    for override in ("any", "safe"):
        planner = make_controller("lidar_planner", env.cfg, guide_override=override, guide_slack=0.0)
        planner.bind_guide(into_person)
        picked[override] = planner(td.clone())["navigator", "action"]
    torch.testing.assert_close(picked["safe"], guide)
    assert not torch.allclose(picked["any"], guide)
    # Nor is any command predicted collision-free for "escape": the guide stands.
    planner = make_controller("lidar_planner", env.cfg, guide_override="escape")
    planner.bind_guide(into_person)
    torch.testing.assert_close(planner(td.clone())["navigator", "action"], guide)
    # With a doomed slack the planner may still choose among the doomed commands: at none it
    # chooses as "any" does; at a slack past any cost gap the guide stands as under "safe".
    for slack, expected in ((0.0, picked["any"]), (1e6, guide)):
        options = {"guide_override": "safe", "guide_slack": 0.0, "doomed_slack": slack}
        planner = make_controller("lidar_planner", env.cfg, **options)
        planner.bind_guide(into_person)
        torch.testing.assert_close(planner(td.clone())["navigator", "action"], expected)
    # One person 2 m ahead, on the way to the goal: turning away escapes even a 1.5 m/s pursuer, so
    # both rules override the guide (straight on, into it) the same way.
    obs["lidar"] = _frames(*[((358, 362, 2.0),)] * 3)[:, None]
    td = TensorDict({"navigator": {"observation": obs}}, batch_size=[1])
    for override in ("any", "safe"):
        planner = make_controller("lidar_planner", env.cfg, guide_override=override, guide_slack=0.0)
        planner.bind_guide(straight)
        picked[override] = planner(td.clone())["navigator", "action"]
    assert not torch.allclose(picked["safe"], straight(td.clone())["navigator", "action"])
    torch.testing.assert_close(picked["safe"], picked["any"])
    # "escape" asks only whether a way out survives the guide's command: one 0.2 s step straight
    # on leaves room to turn away from the person 2 m ahead, so the guide stands; held for the
    # whole horizon (escape_steps = horizon_steps) straight on is the only way out tried, and it
    # collides, so the planner overrides as "safe" does.
    for steps in (1, 8):
        options = {"guide_override": "escape", "escape_steps": steps, "horizon_steps": 8}
        planner = make_controller("lidar_planner", env.cfg, **options)
        planner.bind_guide(straight)
        picked[steps] = planner(td.clone())["navigator", "action"]
    torch.testing.assert_close(picked[1], straight(td.clone())["navigator", "action"])
    torch.testing.assert_close(picked[8], picked["safe"])


def test_an_unknown_guide_override_is_refused():
    with pytest.raises(ConfigError, match=r"controller\.guide_override"):
        controller_config("lidar_planner", guide_override="sometimes")
    with pytest.raises(ConfigError, match=r"controller\.doomed_slack"):
        controller_config("lidar_planner", guide_override="any", doomed_slack=20.0)
    with pytest.raises(ConfigError, match=r"controller\.doomed_slack"):
        controller_config("lidar_planner", guide_override="safe", doomed_slack=-1.0)
    for steps in (0, 9):
        with pytest.raises(ConfigError, match=r"controller\.escape_steps"):
            controller_config("lidar_planner", guide_override="escape", escape_steps=steps, horizon_steps=8)


def test_lidar_guard_is_the_planner_guarding_the_shipped_student_with_safe_overrides():
    from navrl.evaluation.controllers import build_controller

    env = make_env("chasing", num_envs=2, **{"scenario.n_adversaries": 2})
    guard = build_controller("lidar_guard", env.cfg)
    assert (guard.cfg.guide, guard.cfg.guide_override) == ("navrl_robust_dagger", "safe")
    assert guard.guide is not None
    td = env.reset()
    student = build_controller("navrl_robust_dagger", env.cfg)(td.select(*guard.in_keys).clone())
    # At the start nobody is near: the student's command stands.
    torch.testing.assert_close(guard(td.clone())["navigator", "action"], student["navigator", "action"])


def test_safe_nominal_also_overrides_a_guide_that_collides_with_people_keeping_their_course():
    # The tie-break test's crossing person: every command collides in the worst case, so "safe" keeps
    # the guide; driving straight on also collides with it on its course, so "safe_nominal" does not.
    from tensordict import TensorDict

    env = make_env("chasing", num_envs=1, **{"scenario.n_adversaries": 1})
    straight = make_controller("straight", env.cfg)
    view = _crossing_view()
    obs = {"lidar": torch.full((1, 1, 3, 360), MAX_RANGE), "goal_polar": torch.tensor([[[5.0, 0.0]]]),
           "velocity": torch.zeros(1, 1, 2)}  # fmt: skip
    td = TensorDict({"navigator": {"observation": obs}}, batch_size=[1])
    guide = straight(td.clone())["navigator", "action"]
    picked = {}
    for override in ("safe", "safe_nominal"):
        planner = make_controller("lidar_planner", env.cfg, guide_override=override)
        planner.robot_frame_state = lambda *_: view
        planner.bind_guide(straight)
        picked[override] = planner(td.clone())["navigator", "action"]

    def hits_on_course(command: torch.Tensor) -> torch.Tensor:
        people = (view["pose"], view["velocity"], view["goal"], view["half_size"], view["present"])
        cfg, scripted = planner.cfg, planner.scripted
        args = (cfg, command.reshape(1, 2), scripted, "constant_velocity", *people)
        return rollout_costs(*args, v_max=view["v_max"], with_hits=True)[1]

    assert bool(hits_on_course(guide).all())  # the premise: straight on hits the person on its course
    torch.testing.assert_close(picked["safe"], guide)
    assert not torch.allclose(picked["safe_nominal"], guide)
    assert not bool(hits_on_course(picked["safe_nominal"]).any())
