"""Scenarios as data, explicit placement through the reset tensordict, and clear input errors."""

from __future__ import annotations

import dataclasses

import pytest
import torch

import navrl.training.pretrained as pretrained
from navrl.config import load
from navrl.config.schema import ConfigError
from navrl.evaluation import load_scenario, preflight, run_cell, to_eval_config
from navrl.evaluation.runner import cell_game_config
from navrl.evaluation.scenarios import check_placement
from navrl.game import NavigationGame
from navrl.game.outcomes import COLLISION, SUCCESS
from tests.evaluation.conftest import TWO_ROBOTS

EXPLICIT = """
name: {name}
layout: explicit
paradigm: chasing
starts: [[0.0, -3.0, 1.5708], [{x1}, {y1}, 0.0], [2.0, 1.0, 0.5], [-2.0, 4.0, 3.0]]
goals: [[0.5, 3.0]]
half_sizes: [0.1, 0.15, 0.2, 0.25]
controllers: [test, still, still, straight]
"""


def eval_config(*overrides: str):
    return to_eval_config(load("eval.yaml", ["controllers=[straight]", "episodes=4", *overrides]))


def write(tmp_path, text: str, name: str = "mine") -> str:
    path = tmp_path / f"{name}.yaml"
    path.write_text(text)
    return str(path)


def test_explicit_yaml_places_every_agent_exactly(tmp_path):
    sc = load_scenario(write(tmp_path, EXPLICIT.format(name="mine", x1=-1.0, y1=1.0)))
    assert (sc.n_navigators, sc.n_adversaries) == (1, 3)
    assert sc.config.layout == "adversarial" and sc.config.paradigms == ["chasing"]
    assert sc.adversary_drivers == ["still", "still", "straight"]
    cfg = eval_config()
    env = NavigationGame(cell_game_config(sc, cfg))
    state = env.reset(sc.reset_td(4))["state"]
    starts = torch.tensor([[0.0, -3.0, 1.5708], [-1.0, 1.0, 0.0], [2.0, 1.0, 0.5], [-2.0, 4.0, 3.0]])
    assert torch.equal(state["pose"], starts.expand(4, -1, -1))
    assert torch.equal(state["goal"], torch.tensor([[[0.5, 3.0]]]).expand(4, -1, -1))
    assert torch.equal(state["half_size"], torch.tensor([0.1, 0.15, 0.2, 0.25]).expand(4, -1))


def test_explicit_scenario_runs_with_per_agent_drivers(tmp_path):
    cfg = eval_config("time_limit=8")
    sc = load_scenario(write(tmp_path, EXPLICIT.format(name="mine", x1=-1.0, y1=1.0)))
    result = run_cell(sc, "straight", cfg)
    traj = result.trajectory["pose"]  # [T+1, 1, N, 3]
    # Still adversaries never move; the straight chaser closes in on the protagonist.
    assert torch.allclose(torch.as_tensor(traj[:, 0, 1:3]), torch.as_tensor(traj[:1, 0, 1:3]))
    chaser = torch.as_tensor(traj[:, 0, 3, :2]) - torch.as_tensor(traj[:, 0, 0, :2])
    assert chaser.norm(dim=-1)[5] < chaser.norm(dim=-1)[0]
    assert len(result.records) == 4

    two = load_scenario(write(tmp_path, TWO_ROBOTS, "two"))
    assert two.tested().tolist() == [True, False]
    out = run_cell(two, "straight", eval_config("time_limit=10"))
    # Only robot 0 (the controller under test) is scored; both drive to their goals untouched.
    assert len(out.records) == 4 and set(out.records.agent.tolist()) == {0}
    assert set(out.records.outcome.tolist()) == {SUCCESS}
    assert out.records.path_length == pytest.approx([3.5] * 4, abs=0.05)


def test_overlapping_starts_name_the_scenario_and_the_agents(tmp_path):
    sc = load_scenario(write(tmp_path, EXPLICIT.format(name="crowded", x1=0.1, y1=-2.8)))
    with pytest.raises(ConfigError, match=r"scenario 'crowded': the starts of agents 0 and 1 overlap"):
        check_placement(sc, eval_config().env, 1.0)
    cfg = dataclasses.replace(
        eval_config(), scenarios=[write(tmp_path, EXPLICIT.format(name="crowded", x1=0.1, y1=-2.8))]
    )
    with pytest.raises(ConfigError, match="crowded"):
        preflight(cfg)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        (TWO_ROBOTS.replace("[test, straight]", "[test, test, test]"), "controllers has 3 entries for 2"),
        (TWO_ROBOTS.replace("[-2.0, 0.5]]", "[-2.0, 0.5], [1, 1]]"), "3 goals .* only 2 starts"),
        (TWO_ROBOTS.replace("[test, straight]", "[straight, straight]"), "no navigator runs the controller"),
        (TWO_ROBOTS.replace("2.0, 0.5, 3.1416", "2.0, 0.5"), r"starts must be a .*list of \[3 numbers\]"),
        (TWO_ROBOTS.replace("[-2.0, 0.5]]", "[-20.0, 0.5]]"), "lie outside the arena"),
        (TWO_ROBOTS.replace("layout: explicit\n", "layout: swap6\n"), r"need layout: explicit"),
    ],
)
def test_bad_explicit_scenarios_give_clear_errors(tmp_path, text, match):
    with pytest.raises(ConfigError, match=match):
        sc = load_scenario(write(tmp_path, text, "two"))
        check_placement(sc, eval_config().env, 1.0)


def test_unknown_scenario_controller_and_missing_checkpoints_fail_before_any_work(tmp_path, monkeypatch):
    with pytest.raises(ConfigError, match=r"unknown scenario 'nowhere'; available: \[.*'swap6'"):
        preflight(eval_config("scenarios=[nowhere]"))
    with pytest.raises(ConfigError, match=r"unknown controller 'nobody'; available: \[.*'straight'"):
        preflight(eval_config("controllers=[nobody]"))
    with pytest.raises(ConfigError, match="no such file"):
        preflight(eval_config(f"controllers=[{tmp_path}/missing.pt]"))
    odd = write(tmp_path, TWO_ROBOTS.replace("[test, straight]", "[test, still]"), "two")
    with pytest.raises(ConfigError, match=r"unknown controller 'still'"):
        preflight(eval_config(f"scenarios=[{odd}]"))
    monkeypatch.setattr(pretrained, "PRETRAINED_DIR", tmp_path)  # an empty navrl/pretrained
    with pytest.raises(ConfigError, match=r"'navrl_discrete'.*not shipped; shipped policies: \[\]"):
        preflight(eval_config("controllers=[navrl_discrete]"))
    with pytest.raises(ConfigError, match=r"adversary_policy 'suite/cotrained_discrete'.*not shipped"):
        preflight(eval_config("scenarios=[chasing]"))
    preflight(eval_config("scenarios=[chasing]", "adversary_policy=still"))  # no checkpoint needed
    with pytest.raises(ConfigError, match="episodes"):
        eval_config("episodes=0")


def test_circle_and_swap6_score_every_robot():
    cfg = eval_config("time_limit=3")
    circle = run_cell(load_scenario("circle"), "straight", cfg)
    assert len(circle.records) == 4 * 8 and circle.trajectory["pose"].shape[2] == 8
    swap = run_cell(load_scenario("swap6"), "straight", cfg)
    assert len(swap.records) == 4 * 6
    # 3 s at <= 1 m/s cannot reach goals 15 m away: every robot times out.
    assert set(swap.records.outcome.tolist()) <= {3} and swap.records.travel_time.max() == pytest.approx(3.0)


def test_start_jitter_varies_fixed_layouts_reproducibly():
    plain = run_cell(load_scenario("swap6"), "straight", eval_config("time_limit=1"))
    per_row = plain.records.path_length.reshape(4, 6)
    assert (per_row == per_row[:1]).all()  # without jitter every row repeats the same episode
    cfg = eval_config("time_limit=1", "start_jitter=0.2", "keep_rows=4")
    a, b = (run_cell(load_scenario("swap6"), "straight", cfg) for _ in range(2))
    start = torch.as_tensor(a.trajectory["pose"][0, :, :, :2])
    assert (start - start[:1]).abs().max() > 0.01  # rows differ
    assert (start - torch.tensor([7.73, -2.07])[None]).abs()[:, 0].max() <= 0.2 + 1e-6
    assert (a.trajectory["pose"] == b.trajectory["pose"]).all()  # seeded


def test_learned_policies_drive_navigators_and_adversaries(tiny_policy):
    cfg = eval_config("time_limit=2", f"adversary_policy={tiny_policy}", "adversary_deterministic=true")
    sc = load_scenario("chasing")
    preflight(dataclasses.replace(cfg, controllers=[str(tiny_policy)], scenarios=["chasing"]))
    with pytest.raises(ConfigError, match=r"trained with env.lidar=.*n_beams=360.*set env.lidar"):
        preflight(eval_config(f"controllers=[{tiny_policy}]", "env.lidar.n_beams=180"))
    a = run_cell(sc, str(tiny_policy), cfg)
    b = run_cell(sc, str(tiny_policy), cfg)
    assert a.records.path_length.tolist() == b.records.path_length.tolist()  # seeded, deterministic
    assert a.records.path_length.max() > 0
    sampled = dataclasses.replace(cfg, adversary_deterministic=False)
    c, d = run_cell(sc, str(tiny_policy), sampled), run_cell(sc, str(tiny_policy), sampled)
    assert (c.trajectory["pose"] == d.trajectory["pose"]).all()  # sampled, but seeded per cell
    assert set(a.records.outcome.tolist()) <= {SUCCESS, COLLISION, 3, 4}


def test_an_adversary_only_policy_as_controller_fails_with_a_clear_error(tmp_path):
    from navrl.evaluation.controllers import check_adversary, check_controller
    from navrl.training.checkpoint import load_checkpoint, save_checkpoint
    from tests.evaluation.conftest import save_tiny_policy

    payload = load_checkpoint(save_tiny_policy(tmp_path / "both.pt"))
    del payload["modules"]["navigator_actor"]
    path = save_checkpoint(tmp_path / "adversaries.pt", payload | {"frozen_navigator": True})
    with pytest.raises(ConfigError, match=r"no navigator actor.*adversary_policy"):
        check_controller(str(path))
    check_adversary(str(path))  # what it is for
