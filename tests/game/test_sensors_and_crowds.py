"""A noisy LIDAR in the env (seeded, zero noise unchanged) and crowds seen through nearest neighbours."""

from __future__ import annotations

import math

import pytest
import torch
from torchrl.envs.utils import check_env_specs

from navrl.config import ConfigError
from navrl.game.observations import adversary_observation
from navrl.sim import World
from tests.conftest import act, make_env, place

NOISY = {"env.lidar.noise_std": 0.1, "env.lidar.dropout": 0.2}


def _clean_scan(env, td):
    """The exact LIDAR of the env's state, by a noise-free copy of its world: ``[B, K, R]``."""
    s, lidar = td["state"], env.cfg.env.lidar
    world = World(env.world.arena, lidar.n_beams, lidar.max_range)
    return world.scan(s["pose"], s["half_size"], env.n_navigators, s["active"])


def test_zero_noise_keeps_scans_and_layouts_bit_for_bit():
    def roll(**noise):
        env = make_env("mixed", num_envs=6, seed=3, tau=0.6, **noise)
        torch.manual_seed(0)
        return env.rollout(8, break_when_any_done=False)

    default, zero = roll(), roll(**{"env.lidar.noise_std": 0.0, "env.lidar.dropout": 0.0})
    assert torch.equal(
        default["next", "navigator", "observation", "lidar"],
        zero["next", "navigator", "observation", "lidar"],
    )
    assert torch.equal(default["next", "state", "pose"], zero["next", "state", "pose"])
    env = make_env("mixed", num_envs=6, seed=3, tau=0.6)
    td = env.reset()
    assert torch.equal(td["navigator", "observation", "lidar"][:, :, -1], _clean_scan(env, td))


def test_noisy_scans_are_the_exact_scan_plus_noise_and_dropped_beams():
    env = make_env("chasing", num_envs=64, seed=0, tau=1.0, **NOISY)
    clean_env = make_env("chasing", num_envs=64, seed=0, tau=1.0)
    td, td_clean = env.reset(), clean_env.reset()
    # Layouts are drawn before the LIDAR noise: both envs start from the same poses.
    assert torch.equal(td["state", "pose"], td_clean["state", "pose"])
    for _ in range(2):
        td = act(env, td, [0.5, 0.2], [0.3, 0.0])
    noisy, exact = td["navigator", "observation", "lidar"][:, :, -1], _clean_scan(env, td)
    dropped = noisy == 3.5
    near = exact < 3.0  # noise alone cannot lift these to 3.5 m (5 std)
    # Beams that see something: noise only, mean ~0, std ~0.1 m (the clip touches a few near 3.5 m).
    seen = ~dropped & near
    error = (noisy - exact)[seen]
    assert error.numel() > 1000
    assert abs(float(error.mean())) < 0.01
    assert float(error.std()) == pytest.approx(0.1, rel=0.06)
    # Dropped beams: about 20 % of those.
    assert float(dropped[near].float().mean()) == pytest.approx(0.2, abs=0.03)
    assert noisy.min() >= 0 and noisy.max() <= 3.5


def test_noisy_env_same_seed_same_rollout_and_specs_hold():
    def roll(seed):
        env = make_env("mixed", num_envs=4, seed=seed, tau=0.5, **NOISY)
        torch.manual_seed(0)
        return env.rollout(6, break_when_any_done=False)["next", "navigator", "observation", "lidar"]

    assert torch.equal(roll(1), roll(1))
    assert not torch.equal(roll(1), roll(2))
    check_env_specs(make_env("chasing", num_envs=3, seed=1, **NOISY), seed=1)


def test_nearest_neighbours_view_on_a_hand_built_placement():
    # Protagonist at the origin; adversary 0 (agent 1) at (5, 0) facing +x; its fellows at
    # distances 1 (agent 3), 2 (agent 5), 3 (agent 2) and 4 (agent 4) from it.
    pose = torch.tensor(
        [[0, 0, 0], [5, 0, 0], [5, 3, 0], [5, 1, 0], [5, -4, 0], [7, 0, 0]], dtype=torch.float32
    )[None]
    goal = torch.tensor([[2.0, 0.0]])
    n, k, m = 6, 1, 5
    idx = torch.arange(n).expand(m, n)
    others = idx[idx != (k + torch.arange(m))[:, None]].reshape(m, n - 1)
    zero = torch.zeros(1, m, n + 1, 2)
    agents, goal_seen = adversary_observation(pose, goal, k, others, torch.zeros(1), zero, neighbors=2)
    assert agents.shape == (1, m, 3, 2)
    # Adversary 0 sees the protagonist at (-5, 0), then its two nearest fellows in agent order:
    # agent 3 at (0, 1) and agent 5 at (2, 0).
    assert agents[0, 0].tolist() == [[-5.0, 0.0], [0.0, 1.0], [2.0, 0.0]]
    assert goal_seen[0, 0].tolist() == [-3.0, 0.0]
    # A removed fellow is passed over: without agent 3, agent 5 and agent 2 (at (0, 3)) remain.
    present = torch.tensor([[True, True, True, False, True, True]])
    agents, _ = adversary_observation(pose, goal, k, others, torch.zeros(1), zero, 2, present)
    assert agents[0, 0].tolist() == [[-5.0, 0.0], [0.0, 3.0], [2.0, 0.0]]
    # Fewer fellows than slots: the missing ones repeat the protagonist.
    agents, _ = adversary_observation(
        pose[:, :2], goal, k, others[:1, :1], torch.zeros(1), zero[:, :1, :3], 2
    )
    assert agents[0, 0].tolist() == [[-5.0, 0.0], [-5.0, 0.0], [-5.0, 0.0]]
    # As many neighbours as fellows: the full view, unchanged.
    full, _ = adversary_observation(pose, goal, k, others, torch.zeros(1), zero)
    same, _ = adversary_observation(pose, goal, k, others, torch.zeros(1), zero, neighbors=m - 1)
    assert torch.equal(full, same)


def test_env_crowd_of_six_adversaries_sees_two_neighbours_each():
    env = make_env("chasing", num_envs=2, seed=0, tau=1.0, n_adversaries=6, adversary_neighbors=2)
    spec = env.full_observation_spec["adversary", "observation", "agents"]
    assert spec.shape == (2, 6, 3, 2)
    check_env_specs(env, seed=0)
    xy = [[0, 0], [3, 0], [3, 1], [3, -1.5], [-4, 4], [-4, 5.2], [6, 6]]
    pose = [[x, y, 0.0] for x, y in xy]
    td = place(env, pose, [[0.0, 5.0]])
    agents = td["adversary", "observation", "agents"]  # tau=1: noise std 1000^-0.5 = 0.03 m
    # Adversary 0 (agent 1 at (3, 0)): protagonist, then agents 2 (0, 1) and 3 (0, -1.5).
    torch.testing.assert_close(
        agents[:, 0], torch.tensor([[-3.0, 0.0], [0.0, 1.0], [0.0, -1.5]]).expand(2, 3, 2), atol=0.2, rtol=0
    )
    # Adversary 3 (agent 4 at (-4, 4)): its nearest are agent 5 (0, 1.2) and agent 2 (7, -3).
    expected = torch.tensor([[4.0, -4.0], [7.0, -3.0], [0.0, 1.2]])
    torch.testing.assert_close(agents[:, 3], expected.expand(2, 3, 2), atol=0.2, rtol=0)


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("env.lidar.noise_std", -0.1, r"env.lidar.noise_std=-0.1.*\[0.0, inf\]"),
        ("env.lidar.noise_std", math.nan, r"env.lidar.noise_std=nan"),
        ("env.lidar.dropout", 1.5, r"env.lidar.dropout=1.5.*\[0.0, 1.0\]"),
        ("env.adversary_neighbors", -1, r"env.adversary_neighbors=-1.*integer >= 0"),
    ],
)
def test_bad_sensor_and_view_values_name_the_key(key, value, message):
    with pytest.raises(ConfigError, match=message):
        make_env("chasing", num_envs=2, **{key: value})


@pytest.mark.slow
def test_compiled_noisy_crowd_step_matches_eager():
    def roll(compiled):
        env = make_env(
            "mixed",
            num_envs=6,
            seed=2,
            tau=0.8,
            n_adversaries=5,
            adversary_neighbors=2,
            compile=compiled,
            **NOISY,
        )
        torch.manual_seed(0)
        return env.rollout(8, break_when_any_done=False)

    eager, compiled = roll(False), roll(True)
    for key in [
        ("next", "navigator", "observation", "lidar"),
        ("next", "adversary", "observation", "agents"),
    ]:
        torch.testing.assert_close(compiled[key], eager[key], atol=1e-4, rtol=1e-4)
