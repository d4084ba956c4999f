"""Scripted adversaries (navrl/game/scripted.py) and the per-row opponent draws of the env."""

from __future__ import annotations

import dataclasses
import math

import pytest
import torch
from tensordict import TensorDict

from navrl.config.schema import (
    SCRIPTED_STRATEGIES,
    ConfigError,
    EnvConfig,
    GameConfig,
    OpponentConfig,
    ProceduralConfig,
)
from navrl.game import NavigationGame
from navrl.game.scripted import OpponentMix, ScriptedAdversary, intercept_point, row_uniforms, steer_towards

ADV = "adversary"


def _state(pose, velocity, goal, tau=1.0, opponent=0, draw=0.5):
    """A batch-1 tensordict holding the privileged state the scripted drivers read."""
    pose = torch.tensor([pose], dtype=torch.float32)
    b = pose.shape[0]
    state = {
        "pose": pose,
        "velocity": torch.tensor([velocity], dtype=torch.float32),
        "goal": torch.tensor([goal], dtype=torch.float32),
        "tau": torch.full((b, 1), tau),
        "opponent": torch.full((b, 1), opponent, dtype=torch.int64),
        "opponent_draw": torch.full((b, 1), draw),
    }
    return TensorDict({"state": TensorDict(state, [b])}, [b])


def test_intercept_point_hand_computed():
    # Target at (5, 0) moving +y at 1 m/s, chaser at the origin at 2 m/s: 25 + t^2 = 4 t^2.
    t = 5 / math.sqrt(3)
    p = intercept_point(
        torch.zeros(1, 2), torch.tensor([[5.0, 0.0]]), torch.tensor([[0.0, 1.0]]), torch.tensor([2.0]), 10.0
    )
    assert torch.allclose(p, torch.tensor([[5.0, t]]), atol=1e-5)
    # Equal speeds, target fleeing straight away: never caught, look ahead the whole horizon.
    p = intercept_point(
        torch.zeros(1, 2), torch.tensor([[1.0, 0.0]]), torch.tensor([[1.0, 0.0]]), torch.tensor([1.0]), 3.0
    )
    assert torch.allclose(p, torch.tensor([[4.0, 0.0]]))
    # Equal speeds, target coming head-on at 1 m/s from 4 m: they meet halfway after 2 s.
    p = intercept_point(
        torch.zeros(1, 2), torch.tensor([[4.0, 0.0]]), torch.tensor([[-1.0, 0.0]]), torch.tensor([1.0]), 3.0
    )
    assert torch.allclose(p, torch.tensor([[2.0, 0.0]]), atol=1e-5)


def test_steer_towards_turns_then_drives():
    pose = torch.tensor([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    target = torch.tensor([[2.0, 0.0], [0.0, 2.0], [-2.0, 0.0]])
    cmd = steer_towards(pose, target, torch.ones(3), omega_max=1.0)
    assert torch.allclose(cmd[0], torch.tensor([1.0, 0.0]))  # straight ahead: full speed
    assert cmd[1, 0].abs() < 1e-6 and cmd[1, 1] == 1.0  # 90 deg left: turn in place, left
    assert cmd[2, 0].abs() < 1e-6 and cmd[2, 1].abs() == 1.0  # behind: turn in place


def test_strategies_drive_as_specified():
    env = EnvConfig()
    # Robot at the origin heading +x at 1 m/s, goal at (6, 0); one adversary at (3, 3) facing -y.
    td = _state([[0, 0, 0], [3, 3, -math.pi / 2]], [[1, 0], [0, 0]], [[[6, 0]]][0])
    every = ScriptedAdversary(env).commands(td["state"])[0, 0]  # [strategies, 2]
    pursuit, lead, block = (every[SCRIPTED_STRATEGIES.index(s)] for s in ("pursuit", "lead", "blocker"))
    # Pursuit aims at the robot (down-left: turn right, omega < 0); interception aims ahead of it
    # (straight down, almost no turn); the blocker aims at its post near the goal (down-right: left).
    assert pursuit[1] < -0.5
    assert abs(lead[1]) < abs(pursuit[1]) and lead[0] > pursuit[0]
    assert block[1] > 0.5
    # Speed: v_max(tau=1) = 1.5 m/s in the default aggressiveness, never more.
    assert every[:, 0].max() <= 1.5 + 1e-6


def test_blocker_holds_its_post_and_charges_when_close():
    env = EnvConfig()
    oc = env.opponents
    guard = oc.guard_distance[0] + 0.5 * (oc.guard_distance[1] - oc.guard_distance[0])
    # A single blocker standing on its post, facing the robot: it stays (v ~ 0).
    post = [6.0 - guard, 0.0, math.pi]
    td = _state([[0, 0, 0], post], [[0, 0], [0, 0]], [[6, 0]])
    cmd = ScriptedAdversary(env, strategy="blocker")(td)[ADV, "action"][0, 0]
    assert cmd.abs().max() < 1e-4
    # The robot now within charge_radius straight ahead of it: full speed at the robot.
    td = _state([[post[0] - 0.8, 0, 0], post], [[0, 0], [0, 0]], [[6, 0]])
    cmd = ScriptedAdversary(env, strategy="blocker")(td)[ADV, "action"][0, 0]
    assert torch.allclose(cmd, torch.tensor([1.5, 0.0]), atol=1e-4)


def test_opponent_mix_replaces_only_scripted_rows():
    env = EnvConfig()
    rows = [_state([[0, 0, 0], [3, 3, 0]], [[1, 0], [0, 0]], [[6, 0]], opponent=o) for o in (0, 1, 3)]
    td = torch.cat(rows)
    learned = torch.full((3, 1, 2), 7.0)
    td.set((ADV, "action"), learned.clone())
    out = OpponentMix(env)(td)[ADV, "action"]
    assert torch.equal(out[0], learned[0])
    scripted = ScriptedAdversary(env, speed_from_draw=True).commands(td["state"])
    assert torch.allclose(out[1], scripted[1, :, 0])  # code 1: pursuit
    assert torch.allclose(out[2], scripted[2, :, 2])  # code 3: blocker
    # Speed of training rows: v_max(tau) scaled by speed_scale at the row's draw (0.5).
    low, high = env.opponents.speed_scale
    assert out[1, 0, 0] <= 1.5 * (low + 0.5 * (high - low)) + 1e-6


def _game(**opponents) -> GameConfig:
    env = dataclasses.replace(EnvConfig(compile=False), opponents=OpponentConfig(**opponents))
    game = GameConfig(env=env, num_envs=256, seed=3)
    game.scenario.tau = 0.8
    return game


def test_env_draws_opponents_and_rehearsal_per_row():
    env = NavigationGame(_game(scripted_fraction=0.5, strategies=["lead", "blocker"], tau_rehearsal=0.5))
    state = env.reset()["state"]
    code = state["opponent"].squeeze(-1)
    assert set(code.unique().tolist()) == {0, 2, 3}  # learned, lead, blocker; never pursuit
    assert 0.35 < float((code > 0).float().mean()) < 0.65
    tau = state["tau"].squeeze(-1)
    assert torch.all(tau <= 0.8 + 1e-6) and 0.35 < float((tau < 0.8 - 1e-6).float().mean()) < 0.65
    # A rehearsed row's adversaries take that row's tau: smaller squares.
    half = state["half_size"][:, 1]
    assert torch.allclose(half, (0.1 + 0.3 * tau) / 2)


def test_no_fractions_no_draws_rollouts_unchanged():
    a = NavigationGame(_game(speed_scale=[0.2, 0.3]))  # constants only: still no draws
    b = NavigationGame(_game())
    b._draw_opponents = lambda rows: b.tau[rows]  # the env as it was before opponents existed
    a.reset(), b.reset()
    assert torch.equal(a.rng.get_state(), b.rng.get_state())  # no extra draw from the env's RNG
    torch.manual_seed(0)  # the random actions of rollout() come from torch's RNG
    ra = a.rollout(5, break_when_any_done=False)
    torch.manual_seed(0)
    rb = b.rollout(5, break_when_any_done=False)
    assert torch.equal(ra["next", "state", "pose"], rb["next", "state", "pose"])
    assert torch.all(ra["state", "opponent"] == 0)
    # With a fraction > 0 the same reset does draw (the check above can fail).
    c = NavigationGame(_game(scripted_fraction=0.5))
    c.reset()
    assert not torch.equal(c.rng.get_state(), b.rng.get_state())


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("scripted_fraction", 1.5),
        ("tau_rehearsal", -0.1),
        ("strategies", ["dodge"]),
        ("speed_scale", [0.9, 0.1]),
    ],
)
def test_bad_opponent_config_names_the_key(key, value):
    from navrl.config.schema import validate_env

    env = dataclasses.replace(EnvConfig(), opponents=OpponentConfig(**{key: value}))
    with pytest.raises(ConfigError, match=f"env.opponents.{key}"):
        validate_env(env)


def test_scripted_rows_leave_the_adversary_loss():
    from navrl.training.ppo import PPOLearner

    rows, time, m = 4, 3, 3
    state = TensorDict(
        {
            "active": torch.ones(rows, time, 1 + m, dtype=torch.bool),
            "opponent": torch.tensor([0, 1, 0, 3])[:, None, None].expand(rows, time, 1).clone(),
        },
        [rows, time],
    )
    data = TensorDict(
        {
            "state": state,
            ADV: TensorDict({"action": torch.zeros(rows, time, m, 2)}, [rows, time]),
            "next": TensorDict(
                {
                    "state": state.clone(),
                    ADV: TensorDict(
                        {
                            "terminated": torch.zeros(rows, time, m, 1, dtype=torch.bool),
                            "done": torch.zeros(rows, time, m, 1, dtype=torch.bool),
                        },
                        [rows, time],
                    ),
                },
                [rows, time],
            ),
        },
        [rows, time],
    )
    PPOLearner.mark_valid(data, ADV)
    valid = data[ADV, "valid"].squeeze(-1)  # [rows, time, M]
    assert valid[[0, 2]].all() and not valid[[1, 3]].any()


def test_still_opponents_stand_where_they_were_placed():
    env = NavigationGame(_game(scripted_fraction=1.0, strategies=["still"]))
    td = env.reset()
    start = td["state", "pose"][:, 1:, :2].clone()
    assert td["state", "opponent"].eq(1 + SCRIPTED_STRATEGIES.index("still")).all()
    mix = OpponentMix(env.cfg.env)
    for _ in range(5):
        want = torch.full((*td["state", "pose"].shape[:-2], start.shape[-2], 2), 0.9)  # a learned actor's
        td.set((ADV, "action"), want)
        td.set(("navigator", "action"), torch.zeros(*want.shape[:-2], 1, 2))
        td = env.step(mix(td))["next"]
    moved = (td["state", "pose"][:, 1:, :2] - start).norm(dim=-1)
    active = td["state", "active"][:, 1:]
    assert moved[active].max() < 1e-6  # every scripted row overrode the learned command with (0, 0)


def test_walkers_cross_where_the_robot_started_and_ignore_it():
    env = NavigationGame(_game(scripted_fraction=1.0, strategies=["walker"], speed_scale=[1.0, 1.0]))
    td = env.reset()
    robot_start = td["state", "pose"][:, :1, :2].clone()
    adv = td["state", "pose"][:, 1:].clone()
    mix = OpponentMix(env.cfg.env)
    passed = torch.zeros(adv.shape[:-1], dtype=torch.bool)
    for _ in range(12):
        want = torch.full((*adv.shape[:-2], adv.shape[-2], 2), 0.3)  # a learned actor's: overridden
        td.set((ADV, "action"), want)
        td.set(("navigator", "action"), torch.tensor([0.0, 1.0]).expand(*adv.shape[:-2], 1, 2))
        td = env.step(mix(td))["next"]
        pose = td["state", "pose"][:, 1:]
        active = td["state", "active"][:, 1:]
        # Straight on: the heading never changes and the walker stays on its start line.
        assert torch.allclose(pose[..., 2][active], adv[..., 2][active], atol=1e-5)
        ahead = pose[..., :2] - adv[..., :2]
        cross = ahead[..., 0] * adv[..., 2].sin() - ahead[..., 1] * adv[..., 2].cos()
        assert cross[active].abs().max() < 1e-4
        to_start = (robot_start - adv[..., :2]).norm(dim=-1)
        passed |= active & (ahead.norm(dim=-1) > to_start - 0.2)
    # v = v_max(0.8) = 1.2 m/s (speed_scale 1) whatever the learned actor or the spinning robot did,
    # so in 1.2 s some walkers reach the robot's start point (it spins in place: they hit it).
    assert td["state", "velocity"][:, 1:, 0][td["state", "active"][:, 1:]].sub(1.2).abs().max() < 1e-4
    assert passed.any()


def _command(strategy, td, env=None):
    return ScriptedAdversary(env or EnvConfig(), strategy=strategy)(td)[ADV, "action"][0]


def test_ambusher_waits_facing_the_robot_then_intercepts():
    env = EnvConfig()
    # Robot 3 m away (> ambush_radius 2 m) behind the ambusher's back: no speed, turn towards it.
    far = _state([[0, 0, 0], [3, 0, 0]], [[1, 0], [0, 0]], [[6, 0]])
    cmd = _command("ambush", far)[0]
    assert cmd[0].abs() < 1e-6 and cmd[1].abs() == env.limits.adversary_omega_max
    # Within the radius it plays interception.
    near = _state([[0, 0, 0], [1.5, 1.0, math.pi]], [[1, 0], [0, 0]], [[6, 0]])
    assert torch.allclose(_command("ambush", near), _command("lead", near))


def test_cutoff_aims_at_the_robot_s_line_to_its_goal_not_its_velocity():
    # Robot at the origin driving +y, goal at (6, 0); the adversary at (4, 0) facing it (-x) at
    # 1.5 m/s. Were the robot heading for its goal at 1 m/s they would meet at x = 4 - 1.5 t = t,
    # t = 1.6 s, straight ahead of the adversary: full speed, no turn.
    td = _state([[0, 0, math.pi / 2], [4, 0, math.pi]], [[1, 0], [0, 0]], [[6, 0]])
    assert torch.allclose(_command("cutoff", td)[0], torch.tensor([1.5, 0.0]), atol=1e-5)
    # Interception reads the velocity (+y) instead, so it turns (towards +y: right, facing -x).
    assert _command("lead", td)[0, 1] < -0.1


def test_zigzag_weaves_by_its_distance_to_the_robot():
    env = EnvConfig()
    oc = env.opponents
    # At a quarter wavelength the heading is offset by +zigzag_angle from the bearing to the robot.
    quarter = _state([[0, 0, 0], [oc.zigzag_wavelength / 4, 0, math.pi]], [[0, 0], [0, 0]], [[6, 0]])
    v, omega = _command("zigzag", quarter)[0]
    assert math.isclose(omega.item(), min(2 * oc.zigzag_angle, 1.0), abs_tol=1e-5)
    assert math.isclose(v.item(), 1.5 * math.cos(oc.zigzag_angle) ** 2, rel_tol=1e-5)
    # At half a wavelength the offset is 0: pure pursuit, straight at the robot.
    half = _state([[0, 0, 0], [oc.zigzag_wavelength / 2, 0, math.pi]], [[0, 0], [0, 0]], [[6, 0]])
    assert torch.allclose(_command("zigzag", half), _command("pursuit", half), atol=1e-5)


def test_team_members_play_pursuit_lead_blocker_in_turn():
    adversaries = [[3, 3, 0], [4, -2, 1.0], [5, 1, 2.0], [2, -3, -1.0]]
    td = _state([[0, 0, 0], *adversaries], [[1, 0], [0, 0], [0, 0], [0, 0], [0, 0]], [[6, 0]])
    team = _command("team", td)
    pursuit, lead, blocker = (_command(s, td) for s in ("pursuit", "lead", "blocker"))
    assert torch.allclose(team[0], pursuit[0]) and torch.allclose(team[3], pursuit[3])
    assert torch.allclose(team[1], lead[1]) and torch.allclose(team[2], blocker[2])
    assert not torch.allclose(team[1], pursuit[1])


def test_shadows_hold_posts_ahead_of_the_robot_on_its_goal_line():
    env = EnvConfig()
    # Robot at the origin heading +x, goal straight up (0, 6): two shadows' posts lie 1 m up the
    # goal line (not the heading), 0.6 m apart sideways, at (0.3, 1) and (-0.3, 1). Each shadow
    # stands 2 m above its post facing down: straight ahead at full speed.
    assert env.opponents.shadow_distance == 1.0 and env.opponents.guard_spacing == 0.6
    td = _state(
        [[0, 0, 0], [0.3, 3, -math.pi / 2], [-0.3, 3, -math.pi / 2]], [[1, 0], [0, 0], [0, 0]], [[0, 6]]
    )
    assert torch.allclose(_command("shadow", td), torch.tensor([[1.5, 0.0], [1.5, 0.0]]), atol=1e-5)
    # On its post (within post_tolerance) it slows to arrive_gain * distance and turns to face
    # the robot, which lies behind it.
    on_post = _state([[0, 0, 0], [0.0, 1.05, math.pi / 2]], [[1, 0], [0, 0]], [[0, 6]])
    v, omega = _command("shadow", on_post)[0]
    assert v.abs() <= env.opponents.arrive_gain * 0.05 + 1e-6
    assert math.isclose(omega.abs().item(), env.limits.adversary_omega_max, rel_tol=1e-5)
    # The post moves with the robot: the same shadow 1 m further up is on its post once the robot
    # has come 1 m up too.
    moved = _state([[0, 1, 0], [0.0, 2.05, math.pi / 2]], [[1, 0], [0, 0]], [[0, 6]])
    assert torch.allclose(_command("shadow", moved), _command("shadow", on_post), atol=1e-5)


def test_pincers_take_flank_slots_then_charge_from_inside_the_ring():
    env = EnvConfig()
    radius = env.opponents.pincer_radius
    # Robot at the origin heading +x, three pincers: slots at 90, 210 and 330 degrees on the ring.
    # Each stands 4 m out on its own slot's ray facing the robot, so its slot lies straight ahead.
    angles = [math.pi / 2 + 2 * math.pi * j / 3 for j in range(3)]
    adversaries = [[4 * math.cos(a), 4 * math.sin(a), a + math.pi] for a in angles]
    td = _state([[0, 0, 0], *adversaries], [[1, 0], [0, 0], [0, 0], [0, 0]], [[6, 0]])
    assert torch.allclose(_command("pincer", td), torch.tensor([[1.5, 0.0]] * 3), atol=1e-5)
    # The slots turn with the robot's heading: heading +y puts the first slot at (-1.2, 0), which
    # the first pincer (above the robot, facing down) must turn right (towards -x) to reach.
    turned = _state([[0, 0, math.pi / 2], *adversaries], [[1, 0], [0, 0], [0, 0], [0, 0]], [[6, 0]])
    assert _command("pincer", turned)[0, 1] < -0.1
    # Inside the ring it intercepts, as lead does.
    inside = _state([[0, 0, 0], [0.5, 0.5, math.pi]], [[1, 0], [0, 0]], [[6, 0]])
    assert math.hypot(0.5, 0.5) < radius
    assert torch.allclose(_command("pincer", inside), _command("lead", inside))


def test_opponent_mix_computes_only_the_drawn_strategies_and_keeps_their_codes():
    env = dataclasses.replace(EnvConfig(), opponents=OpponentConfig(strategies=["zigzag", "ambush"]))
    codes = [1 + SCRIPTED_STRATEGIES.index(s) for s in ("zigzag", "ambush")]
    rows = [_state([[0, 0, 0], [1.5, 1, 2.0]], [[1, 0], [0, 0]], [[6, 0]], opponent=o) for o in codes]
    td = torch.cat(rows)
    td.set((ADV, "action"), torch.zeros(2, 1, 2))
    out = OpponentMix(env)(td)[ADV, "action"]
    every = ScriptedAdversary(env, speed_from_draw=True).commands(td["state"])
    assert torch.allclose(out[0], every[0, :, codes[0] - 1])
    assert torch.allclose(out[1], every[1, :, codes[1] - 1])
    with pytest.raises(ValueError, match="dodge"):
        ScriptedAdversary(env, among=("pursuit", "dodge"))


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("ambush_radius", -1.0),
        ("zigzag_angle", 2.0),
        ("zigzag_wavelength", 0.0),
        ("shadow_distance", -0.5),
        ("pincer_radius", 0.0),
        ("orbit_radius", 0.0),
        ("orbit_sweep", 2.0),
    ],
)
def test_bad_held_out_constants_name_the_key(key, value):
    from navrl.config.schema import validate_env

    env = dataclasses.replace(EnvConfig(), opponents=OpponentConfig(**{key: value}))
    with pytest.raises(ConfigError, match=f"env.opponents.{key}"):
        validate_env(env)


def _procedural_env(**ranges):
    """EnvConfig whose procedural family is fixed to single values (``[x, x]``) where given."""
    fixed = {"lead_time": [0.0, 0.0], "goal_weight": [0.0, 0.0], "ahead": [0.0, 0.0], "flank": [0.0, 0.0]}
    fixed |= {"charge_radius": [0.1, 0.1], "wait_share": 0.0}
    fixed |= ranges
    return dataclasses.replace(EnvConfig(), opponents=OpponentConfig(procedural=ProceduralConfig(**fixed)))


def test_procedural_posts_follow_the_drawn_constants_by_hand():
    # Robot at the origin heading +x at 0.5 m/s, goal at (4, 0): the goal line is +x, its left +y.
    # lead_time 2 s along the velocity and flank 1 m: post (1, 1). The adversary stands 3 m above
    # it facing down, so it drives straight ahead at full speed (1.5 m/s at tau 1).
    env = _procedural_env(lead_time=[2.0, 2.0], flank=[1.0, 1.0])
    td = _state([[0, 0, 0], [1, 4, -math.pi / 2]], [[0.5, 0], [0, 0]], [[4, 0]])
    assert torch.allclose(_command("procedural", td, env), torch.tensor([[1.5, 0.0]]), atol=1e-5)
    # goal_weight 1 aims along the straight line to the goal at the navigator's top speed instead
    # (1 m/s: post (2, 1)); ahead 1 m shifts it to (3, 1).
    v_max = env.limits.navigator_v_max
    env = _procedural_env(lead_time=[2.0, 2.0], flank=[1.0, 1.0], goal_weight=[1.0, 1.0], ahead=[1.0, 1.0])
    td = _state([[0, 0, 0], [1 + 2 * v_max, 4, -math.pi / 2]], [[0.5, 0], [0, 0]], [[4, 0]])
    assert torch.allclose(_command("procedural", td, env), torch.tensor([[1.5, 0.0]]), atol=1e-5)
    # Facing -x, its post below it lies to its left: it turns anticlockwise towards it.
    td = _state([[0, 0, 0], [1 + 2 * v_max, 4, math.pi]], [[0.5, 0], [0, 0]], [[4, 0]])
    assert _command("procedural", td, env)[0, 1] > 0.1


def test_procedural_charges_inside_its_radius_and_waits_outside_its_wait_radius():
    near = _state([[0, 0, 0], [1, 0.5, 2.0]], [[0.5, 0], [0, 0]], [[4, 0]])
    charging = _procedural_env(flank=[1.0, 1.0], charge_radius=[2.0, 2.0])
    assert torch.allclose(_command("procedural", near, charging), _command("pursuit", near))
    holding = _procedural_env(flank=[1.0, 1.0])
    assert not torch.allclose(_command("procedural", near, holding), _command("pursuit", near))
    # Every adversary waits (wait_share 1) until the robot is within 2 m: at 3 m it stands still
    # turning to face the robot, at 1.1 m it plays the family's post as before.
    waiting = _procedural_env(flank=[1.0, 1.0], wait_share=1.0, wait_radius=[2.0, 2.0])
    far = _state([[0, 0, 0], [3, 0, 0]], [[0.5, 0], [0, 0]], [[4, 0]])
    v, omega = _command("procedural", far, waiting)[0]
    assert v == 0.0 and omega.abs() > 0.1
    assert torch.allclose(_command("procedural", near, waiting), _command("procedural", near, holding))


def test_procedural_draws_are_fixed_per_episode_and_differ_between_rows_and_adversaries():
    g = torch.Generator().manual_seed(0)
    goal = torch.rand(512, 2, generator=g) * 8 - 4
    draw = torch.full((512,), 0.5)  # evaluation rows all carry 0.5
    u = row_uniforms(goal, draw, 3, 7)
    assert u.shape == (512, 3, 7) and u.min() >= 0 and u.max() <= 1
    assert torch.equal(u, row_uniforms(goal.clone(), draw.clone(), 3, 7))  # deterministic
    assert abs(u.mean().item() - 0.5) < 0.02 and abs(u.std().item() - 12**-0.5) < 0.02  # ~U[0, 1]
    assert (u[:, 0] != u[:, 1]).float().mean() > 0.99  # adversaries draw apart
    assert (u[1:] != u[:-1]).float().mean() > 0.99  # rows draw apart
    assert abs(torch.corrcoef(u.reshape(-1, 7).T)[0, 1:].abs().max().item()) < 0.06  # constants apart
    # opponent_draw alone (training rows, one goal) also moves every constant.
    other = row_uniforms(goal, torch.full((512,), 0.25), 3, 7)
    assert (other != u).float().mean() > 0.99


def test_orbiters_aim_round_the_ring_in_alternating_directions():
    env = EnvConfig()
    r, sweep = env.opponents.orbit_radius, env.opponents.orbit_sweep
    # Robot at the origin; orbiter 0 at (2, 0) aims anticlockwise, orbiter 1 at (-2, 0) clockwise.
    targets = [
        (r * math.cos(sweep), r * math.sin(sweep)),
        (r * math.cos(math.pi - sweep), r * math.sin(math.pi - sweep)),
    ]
    headings = [math.atan2(ty - 0, tx - x) for (tx, ty), x in zip(targets, (2, -2), strict=True)]
    td = _state([[0, 0, 0], [2, 0, headings[0]], [-2, 0, headings[1]]], [[1, 0], [0, 0], [0, 0]], [[6, 0]])
    assert torch.allclose(_command("orbit", td), torch.tensor([[1.5, 0.0], [1.5, 0.0]]), atol=1e-5)
    assert headings[0] > math.pi / 2 and headings[1] < math.pi / 2  # one goes up-left, one up-right


def test_mirrors_head_for_the_robots_reflection_through_its_goal():
    # Robot at the origin, goal (4, 0): reflection (8, 0), two mirrors' targets 0.6 m apart
    # sideways, (8, -0.3) and (8, 0.3). Each stands 2 m beyond its target facing it.
    td = _state([[0, 0, 0], [10, -0.3, math.pi], [10, 0.3, math.pi]], [[1, 0], [0, 0], [0, 0]], [[4, 0]])
    assert torch.allclose(_command("mirror", td), torch.tensor([[1.5, 0.0], [1.5, 0.0]]), atol=1e-5)
    # Once the robot stands on its goal the target is the goal itself.
    there = _state([[4, 0, 0], [6, 0, math.pi]], [[1, 0], [0, 0]], [[4, 0]])
    assert torch.allclose(_command("mirror", there), torch.tensor([[1.5, 0.0]]), atol=1e-5)
    # Within charge_radius (1 m) of the robot it charges, as a blocker: it heads for the robot.
    near = _state([[0, 0, 0], [0.5, 0.5, 0.0]], [[1, 0], [0, 0]], [[4, 0]])
    assert torch.allclose(_command("mirror", near), _command("pursuit", near))
