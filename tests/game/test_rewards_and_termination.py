"""Rewards term by term against the paper's formulas, and the termination rules."""

from __future__ import annotations

import math

import pytest
import torch

from navrl.config.schema import ConfigError, RewardConfig
from navrl.game.rewards import adversary_reward_terms, navigator_reward_terms
from tests.conftest import act, make_env, place

DT = 0.1


def test_navigator_terms_match_formulas():
    cfg = RewardConfig()
    prev = torch.tensor([[3.0, 0.6, 2.0, 2.0]])
    now = torch.tensor([[2.9, 0.45, 2.05, 2.0]])
    collided = torch.tensor([[False, False, True, False]])
    omega = torch.tensor([[0.5, 1.0, -1.2, 1.06]])
    t = navigator_reward_terms(prev, now, collided, omega, cfg, DT)
    assert torch.allclose(t["progress"], 2.5 * (prev - now))
    assert t["goal"].tolist() == [[0.0, 15.0, 0.0, 0.0]]
    assert t["collision"].tolist() == [[0.0, 0.0, -15.0, 0.0]]
    assert torch.allclose(t["angular"], torch.tensor([[0.0, 0.0, -0.12, -0.106]]))
    assert t["time"].tolist() == [[0.0] * 4]  # the paper has no time term
    timed = navigator_reward_terms(prev, now, collided, omega, RewardConfig(time_weight=-0.5), DT)
    assert torch.allclose(timed["time"], torch.full((1, 4), -0.05))


def test_adversary_terms_match_formulas():
    cfg = RewardConfig()
    prev = torch.tensor([[2.0, 3.0], [2.0, 3.0]])
    now = torch.tensor([[1.8, 3.1], [1.8, 3.1]])
    hit = torch.tensor([[True, False], [False, False]])
    progress = torch.tensor([[0.1], [0.1]])
    blocking = torch.tensor([[False], [True]])
    t = adversary_reward_terms(prev, now, hit, progress, blocking, cfg)
    assert torch.allclose(t["closing"], 2.5 * (prev - now))
    assert t["hit"].tolist() == [[15.0, 0.0], [0.0, 0.0]]
    assert torch.allclose(t["protagonist_progress"], torch.tensor([[0.0, 0.0], [-0.25, -0.25]]))


def test_progress_reward_in_the_env(far_adversaries):
    env = make_env("chasing", num_envs=1, seed=0)
    td = place(env, [[0.0, 0.0, 0.0], *far_adversaries], [[5.0, 0.0]])
    nxt = act(env, td, [1.0, 0.0])
    assert nxt["navigator", "reward"].item() == pytest.approx(2.5 * 1.0 * DT, abs=1e-5)
    assert nxt["navigator", "info", "progress"].item() == pytest.approx(0.25, abs=1e-5)
    assert not nxt["done"].item()
    # Turning on the spot makes no progress; along an arc the progress is the exact chord's.
    nxt = act(env, td, [0.0, 1.0])
    assert nxt["navigator", "reward"].item() == pytest.approx(0.0, abs=1e-6)


def test_goal_reward_and_termination(far_adversaries):
    env = make_env("blocking", num_envs=1, seed=0)
    td = place(env, [[0.0, 0.0, 0.0], *far_adversaries], [[0.55, 0.0]])
    nxt = act(env, td, [1.0, 0.0])
    info = nxt["navigator", "info"]
    assert info["goal"].item() == 15.0 and info["arrived"].item()
    assert nxt["navigator", "reward"].item() == pytest.approx(15.0 + 2.5 * 0.1, abs=1e-5)
    assert nxt["terminated"].item() and not nxt["truncated"].item()
    assert nxt["navigator", "terminated"].all() and nxt["adversary", "done"].all()
    # Blocking adversaries pay for the protagonist's progress.
    assert nxt["adversary", "info", "protagonist_progress"].flatten().tolist() == pytest.approx(
        [-0.25] * 3, abs=1e-5
    )


def test_collision_with_an_adversary_ends_the_row_and_pays_the_hitter():
    env = make_env("chasing", num_envs=1, seed=0, tau=1.0)
    # Protagonist (side 0.2) at the origin; adversary 0 (side 0.4) 0.5 m ahead, facing it.
    pose = [[0.0, 0.0, 0.0], [0.5, 0.0, math.pi], [-8.0, -8.0, 0.0], [8.0, -8.0, 0.0]]
    td = place(env, pose, [[5.0, 0.0]])
    nxt = act(env, td, [1.0, 0.0], [1.5, 0.0])  # gap 0.2 m closes by 0.25 m
    assert nxt["navigator", "info", "collided"].item()
    assert nxt["navigator", "info", "collision"].item() == -15.0
    assert nxt["terminated"].item()
    hit = nxt["adversary", "info", "hit"].flatten().tolist()
    assert hit == [15.0, 0.0, 0.0]
    closing = nxt["adversary", "info", "closing"].flatten()
    assert closing[0].item() == pytest.approx(2.5 * (0.5 - 0.25), abs=1e-5)
    assert nxt["adversary", "info", "protagonist_progress"].abs().sum() == 0, "chasing: no such term"


def test_adversary_adversary_collision_ends_row_under_end_row_rule():
    env = make_env("crossing", num_envs=1, seed=0, tau=1.0, adversary_crash="end_row")
    pose = [[0.0, 0.0, 0.0], [5.0, 5.0, 0.0], [5.6, 5.0, math.pi], [-8.0, -8.0, 0.0]]
    td = place(env, pose, [[0.0, 5.0]])
    nxt = act(env, td, [0.0, 0.0], [1.5, 0.0])
    assert nxt["terminated"].item()
    assert not nxt["navigator", "info", "collided"].item()
    assert nxt["navigator", "reward"].item() == 0.0
    assert nxt["adversary", "info", "hit"].abs().sum() == 0
    assert nxt["adversary", "info", "crashed"].squeeze(-1).tolist() == [[True, True, False]]


def test_crashed_adversaries_leave_the_world_and_the_robot_goes_on():
    # Adversaries 1 and 2 meet head-on in front of the robot (their 0.4 m squares are 0.2 m apart
    # and close by 2 x 0.15 m per step); adversary 3 is parked far away.
    env = make_env("crossing", num_envs=1, seed=0, tau=1.0)
    pose = [[0.0, 0.0, 0.0], [1.3, 0.0, 0.0], [1.9, 0.0, math.pi], [-8.0, -8.0, 0.0]]
    td = place(env, pose, [[5.0, 0.0]])
    ahead_before = td["navigator", "observation", "lidar"][0, 0, -1, 0].item()
    assert ahead_before == pytest.approx(1.3 - 0.2, abs=1e-4)  # the near face of adversary 1
    nxt = act(env, td, [0.0, 0.0], [1.5, 0.0])
    assert not nxt["terminated"].item() and not nxt["done"].item()
    assert nxt["adversary", "info", "crashed"].squeeze(-1).tolist() == [[True, True, False]]
    assert nxt["state", "active"].tolist() == [[True, False, False, True]]
    # Gone from the LIDAR: beam 0 now reads the wall 10 m away, clipped to the range.
    assert nxt["navigator", "observation", "lidar"][0, 0, -1, 0].item() == pytest.approx(3.5)
    # Removed adversaries stand still, earn nothing, and nobody collides with them.
    nxt2 = act(env, nxt, [1.0, 0.0], [1.5, 0.0])
    pose2 = nxt2["state", "pose"][0]
    assert torch.equal(pose2[1:3], nxt["state", "pose"][0, 1:3])
    assert nxt2["adversary", "reward"][0, :2].abs().sum() == 0
    assert not nxt2["navigator", "info", "collided"].item()
    # The robot drives straight through where they stood: no collision, the episode goes on.
    for _ in range(15):
        nxt2 = act(env, nxt2, [1.0, 0.0], [0.0, 0.0])
        assert not nxt2["navigator", "info", "collided"].item()
    assert nxt2["state", "pose"][0, 0, 0].item() > 1.5


def test_time_weight_costs_each_step_under_way_and_nothing_after(far_adversaries):
    env = make_env("chasing", num_envs=1, seed=0, **{"env.rewards.time_weight": -0.5})
    td = place(env, [[0.0, 0.0, 0.0], *far_adversaries], [[5.0, 0.0]])
    nxt = act(env, td, [0.0, 0.0])  # standing still: no progress, only the time cost
    assert nxt["navigator", "reward"].item() == pytest.approx(-0.5 * DT, abs=1e-6)
    assert nxt["navigator", "info", "time"].item() == pytest.approx(-0.05, abs=1e-6)
    nxt = act(env, td, [1.0, 0.0])
    assert nxt["navigator", "reward"].item() == pytest.approx(2.5 * DT - 0.5 * DT, abs=1e-5)


def test_positive_time_weight_is_refused_naming_the_key():
    with pytest.raises(ConfigError, match=r"env\.rewards\.time_weight.*\[-inf, 0\.0\]"):
        make_env("chasing", num_envs=1, **{"env.rewards.time_weight": 0.1})


def test_invalid_adversary_crash_rule_names_the_key():
    with pytest.raises(ConfigError, match=r"env\.adversary_crash"):
        make_env("chasing", num_envs=1, adversary_crash="bounce")


def test_wall_collision(far_adversaries):
    env = make_env("chasing", num_envs=1, seed=0)
    td = place(env, [[9.8, 0.0, 0.0], *far_adversaries], [[5.0, 0.0]])
    nxt = act(env, td, [1.0, 0.0])  # front face reaches 9.8 + 0.1 + 0.1 = 10.0: the wall
    assert nxt["navigator", "info", "collided"].item() and nxt["terminated"].item()


def test_angular_penalty_applies_beyond_threshold(far_adversaries):
    env = make_env("chasing", num_envs=1, seed=0, navigator_omega_max=2.0)
    td = place(env, [[0.0, 0.0, 0.0], *far_adversaries], [[5.0, 0.0]])
    assert act(env, td, [0.0, 1.5])["navigator", "info", "angular"].item() == pytest.approx(-0.15)
    assert act(env, td, [0.0, 1.0])["navigator", "info", "angular"].item() == 0.0


def test_time_limit_truncates(far_adversaries):
    env = make_env("chasing", num_envs=2, seed=0, max_steps=5)
    td = place(env, [[0.0, 0.0, 0.0], *far_adversaries], [[5.0, 0.0]])
    flags = []
    for _ in range(5):
        nxt = act(env, td, [0.0, 0.0])
        flags.append((nxt["truncated"].all().item(), nxt["terminated"].any().item()))
        td = nxt
    assert flags == [(False, False)] * 4 + [(True, False)]


def test_multi_robot_arrived_robot_stops_and_row_ends_when_all_done():
    env = make_env("circle", num_envs=1, seed=0, n_navigators=2, circle_radius=4.0)
    pose = [[0.0, 0.0, 0.0], [0.0, 3.0, 0.0]]
    td = place(env, pose, [[0.55, 0.0], [5.0, 3.0]])
    nxt = act(env, td, [1.0, 0.0])
    assert nxt["navigator", "info", "arrived"].flatten().tolist() == [True, False]
    assert nxt["state", "active"].flatten().tolist() == [False, True]
    assert not nxt["done"].item()
    nxt2 = act(env, nxt, [1.0, 0.0])
    assert torch.allclose(nxt2["state", "pose"][0, 0], nxt["state", "pose"][0, 0]), "arrived robot stays"
    assert nxt2["state", "velocity"][0, 0].abs().sum() == 0
    assert nxt2["navigator", "reward"][0, 0].item() == 0.0
    assert nxt2["navigator", "reward"][0, 1].item() == pytest.approx(0.25, abs=1e-5)
    # Robot 0 starts inside its goal radius and parks; robot 1 then drives into its square.
    env2 = make_env("circle", num_envs=1, seed=0, n_navigators=2)
    td = place(env2, [[0.0, 0.0, 0.0], [0.28, 0.0, math.pi]], [[0.0, 0.4], [-5.0, 3.0]])
    out = act(env2, td, [0.0, 0.0])
    assert out["navigator", "info", "arrived"].flatten().tolist() == [True, False]
    assert not out["done"].item()
    out = act(env2, out, [[1.0, 0.0], [1.0, 0.0]])
    assert out["navigator", "info", "collided"].flatten().tolist() == [False, True]
    assert out["navigator", "info", "collision"].flatten().tolist() == [0.0, -15.0]
    assert out["done"].item() and out["terminated"].item()


def test_adversary_observation_noise_follows_rho2():
    def spread(tau):
        env = make_env("chasing", num_envs=512, seed=0, tau=tau)
        td = env.reset()
        pose, goal = td["state", "pose"], td["state", "goal"][:, 0]
        # Exact goal in adversary 1's frame.
        p = pose[:, 1]
        d = goal - p[:, :2]
        c, s = torch.cos(p[:, 2]), torch.sin(p[:, 2])
        exact = torch.stack((c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]), -1)
        return (td["adversary", "observation", "goal"][:, 0] - exact).std().item()

    assert spread(0.0) == pytest.approx(1 / math.sqrt(0.2), rel=0.1)
    assert spread(1.0) == pytest.approx(1 / math.sqrt(1000.0), rel=0.1)


def test_adversary_observation_frame_and_order():
    env = make_env("chasing", num_envs=1, seed=0, tau=1.0, rho2=[1e12, 1e12])
    pose = [[0.0, 0.0, 0.0], [2.0, 0.0, math.pi / 2], [-3.0, 0.0, 0.0], [0.0, -4.0, 0.0]]
    td = place(env, pose, [[4.0, 1.0]])
    agents = td["adversary", "observation", "agents"][0, 0]  # adversary 1 sees 0, 2, 3
    expected = torch.tensor([[0.0, 2.0], [0.0, 5.0], [-4.0, 2.0]])  # its +x is world +y
    assert torch.allclose(agents, expected, atol=1e-4)
    assert torch.allclose(td["adversary", "observation", "goal"][0, 0], torch.tensor([1.0, -2.0]), atol=1e-4)
