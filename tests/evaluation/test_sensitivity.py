"""The sensitivity study: a swept parameter really changes the env; the CLI runs end to end."""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys

import pytest
import torch

from navrl.config.eval_schema import EvalConfig, validate_eval
from navrl.config.schema import ConfigError, EnvConfig, LidarConfig
from navrl.evaluation.controllers import build_adversary, check_adversary, check_sensors
from navrl.evaluation.runner import cell_game_config, run_cell
from navrl.evaluation.scenarios import load_scenario, with_adversaries
from navrl.evaluation.sensitivity import at_point, check_points, check_sweep
from navrl.game import NavigationGame
from navrl.game.aggressiveness import aggressiveness
from navrl.sim import World


@pytest.mark.parametrize(("parameter", "value"), [("max_speed", 0.7), ("side", 0.25), ("rho2", 16.0)])
def test_a_swept_parameter_is_what_the_env_applies(parameter, value):
    cfg = at_point(EvalConfig(episodes=4, tau=1.0, adversary_policy="straight"), parameter, value)
    env = NavigationGame(cell_game_config(load_scenario("chasing"), cfg))
    agg = aggressiveness(env.tau, env.cfg.env.aggressiveness)
    got = {
        "max_speed": agg.max_speed,
        "side": 2 * env.reset()["state", "half_size"][:, 1:],
        "rho2": agg.noise_std,
    }
    expected = value if parameter != "rho2" else value**-0.5
    assert got[parameter].flatten().tolist() == pytest.approx([expected] * got[parameter].numel())


def test_tau_point_sets_tau_and_bad_sweeps_name_the_key():
    assert at_point(EvalConfig(), "tau", 0.25).tau == 0.25
    with pytest.raises(ConfigError, match=r"sweep\.speed"):
        check_sweep({"speed": [1.0]})
    with pytest.raises(ConfigError, match=r"sweep\.tau"):
        check_sweep({"tau": [1.5]})


def test_cli_runs_a_tiny_study(tmp_path):
    run = tmp_path / "run"
    cmd = [
        sys.executable, "-m", "navrl.cli.study", "sensitivity", "controllers=[straight]", "scenario=chasing",
        "adversary_policy=straight", "episodes=12", "parameters=[max_speed]", "sweep.max_speed=[0.0,1.5]",
        "time_limit=10", f"hydra.run.dir={run}",
    ]  # fmt: skip
    proc = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ, "OMP_NUM_THREADS": "1"})
    assert proc.returncode == 0, proc.stderr[-2000:]
    records = json.loads((run / "sensitivity.json").read_text())
    assert [(r["parameter"], r["value"]) for r in records] == [("max_speed", 0.0), ("max_speed", 1.5)]
    still, fast = records
    assert still["success_rate"] > fast["success_rate"]  # a standing chaser is easier to pass
    assert (run / "figures" / "sensitivity_max_speed.png").is_file()


@pytest.mark.parametrize(
    ("parameter", "value", "field"), [("lidar_noise", 0.15, "noise_std"), ("beam_dropout", 0.4, "dropout")]
)
def test_a_sensor_point_corrupts_the_navigators_scans(parameter, value, field):
    cfg = at_point(EvalConfig(episodes=8, tau=1.0, adversary_policy="straight"), parameter, value)
    env = NavigationGame(cell_game_config(load_scenario("chasing"), cfg))
    assert getattr(env.cfg.env.lidar, field) == value and getattr(env.world, field) == value
    td = env.reset()
    s = td["state"]
    lidar = env.cfg.env.lidar
    exact = World(env.world.arena, lidar.n_beams, lidar.max_range).scan(s["pose"], s["half_size"], 1)
    seen = td["navigator", "observation", "lidar"][:, :, -1]
    # (a compiled reset scans to within float rounding of the eager World: compare with a margin)
    changed = ((seen - exact).abs() > 1e-4) & (exact < 3.0)
    fraction = float(changed.float().sum() / (exact < 3.0).sum())
    # Noise moves every beam that sees something; dropout about 40 % of them.
    assert fraction == (pytest.approx(1.0) if parameter == "lidar_noise" else pytest.approx(value, abs=0.1))


def test_a_crowd_point_resizes_the_scenario_and_a_learned_adversary_drives_it(tiny_policy):
    base = EvalConfig(episodes=3, tau=1.0, adversary_policy=str(tiny_policy), time_limit=0.5)
    cfg = at_point(base, "n_adversaries", 6)
    game = cell_game_config(load_scenario("chasing"), cfg)
    # The tiny policy was trained with 3 adversaries: each sees the protagonist + its 2 nearest.
    assert game.scenario.n_adversaries == 6 and game.env.adversary_neighbors == 2
    env = NavigationGame(game)
    td = build_adversary(str(tiny_policy), game)(env.reset())
    assert td["adversary", "observation", "agents"].shape == (3, 6, 3, 2)
    assert td["adversary", "action"].shape == (3, 6, 2)
    result = run_cell(load_scenario("chasing"), "straight", cfg)
    assert result.episodes == 3 and result.trajectory["pose"].shape[-2:] == (7, 3)


@pytest.mark.parametrize("driver", ["straight", "still"])
def test_scripted_adversaries_drive_any_crowd(driver):
    cfg = EvalConfig(episodes=2, tau=1.0, adversary_policy=driver, time_limit=0.6, n_adversaries=7)
    result = run_cell(load_scenario("chasing"), "straight", cfg)
    pose = torch.from_numpy(result.trajectory["pose"])[:, 0]  # [T+1, 8, 3], first row
    gap = torch.linalg.vector_norm(pose[:, 1:, :2] - pose[:, :1, :2], dim=-1)  # [T+1, 7]
    moved = torch.linalg.vector_norm(pose[-1, 1:, :2] - pose[0, 1:, :2], dim=-1)
    if driver == "straight":  # every chaser closes in on the protagonist
        assert bool((gap[-1] < gap[0]).all())
    else:
        assert float(moved.max()) == 0.0


def test_crowds_that_cannot_be_placed_fail_before_any_episode():
    cfg = EvalConfig(episodes=8, tau=1.0, adversary_policy="straight")
    with pytest.raises(
        ConfigError, match=r"sweep\.n_adversaries=12: 12 adversaries .*scenario\.n_adversaries"
    ):
        check_points(cfg, {"n_adversaries": [3.0, 12.0]}, [load_scenario("blocking")])
    with pytest.raises(ConfigError, match="places its agents explicitly"):
        with_adversaries(load_scenario("explicit/pass_still"), 5)
    with pytest.raises(ConfigError, match="has no adversaries"):
        with_adversaries(load_scenario("swap6"), 5)


def test_noise_is_no_sensor_mismatch_but_the_beam_layout_is(tiny_policy):
    name = str(tiny_policy)
    check_sensors(name, EnvConfig(lidar=LidarConfig(noise_std=0.2, dropout=0.3)))
    check_sensors(name, EnvConfig(lidar=LidarConfig(cull=False)))  # the same readings, cast densely
    with pytest.raises(ConfigError, match=r"env\.lidar"):
        check_sensors(name, EnvConfig(lidar=LidarConfig(n_beams=180)))
    check_adversary(name, EnvConfig(adversary_neighbors=2))
    with pytest.raises(ConfigError, match=r"env.adversary_neighbors=4.*allowed null or 2"):
        check_adversary(name, EnvConfig(adversary_neighbors=4))


@pytest.mark.parametrize(
    ("sweep", "message"),
    [
        ({"lidar_noise": [0.0, -0.1]}, r"sweep\.lidar_noise: .*\[0, inf\]"),
        ({"beam_dropout": [1.2]}, r"sweep\.beam_dropout: .*\[0, 1\]"),
        ({"n_adversaries": [2.5]}, r"sweep\.n_adversaries: .*integers in range \[1, inf\]"),
        ({"n_adversaries": [0]}, r"sweep\.n_adversaries"),
    ],
)
def test_bad_sensor_and_crowd_sweeps_name_the_key(sweep, message):
    with pytest.raises(ConfigError, match=message):
        check_sweep(sweep)


def test_bad_crowd_override_names_the_key():
    with pytest.raises(ConfigError, match=r"n_adversaries=0.*integer >= 1"):
        validate_eval(dataclasses.replace(EvalConfig(), n_adversaries=0))
