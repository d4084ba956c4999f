"""Bad scenario files fail with a ConfigError naming the scenario, never another exception
(benchmarks/fuzz_inputs.py runs 10k mutations; a sample runs here, and one test per bug found)."""

from __future__ import annotations

import dataclasses

import pytest

from benchmarks.fuzz_inputs import run_scenarios
from navrl.config import load
from navrl.config.schema import BoxObstacle, ConfigError, EnvConfig, validate_scenario
from navrl.evaluation import load_scenario, preflight, to_eval_config
from navrl.evaluation.scenarios import check_placement
from tests.evaluation.conftest import TWO_ROBOTS

TWO = TWO_ROBOTS


def write(tmp_path, text: str) -> str:
    path = tmp_path / "fuzzed.yaml"
    path.write_text(text)
    return str(path)


def test_fuzzed_scenarios_never_crash():
    result = run_scenarios(200, seed=1, env_every=4)
    assert result["crash"] == 0, result["crash_examples"]
    assert result["error"] > 50 and result["ok"] > 10  # both sides of the boundary are exercised


@pytest.mark.parametrize(
    ("text", "match"),
    [
        # Before: yaml's ScannerError / ParserError escaped load_scenario.
        ("name: x\nlayout: [\n", "is not valid YAML"),
        ("name: x\n\tlayout: random\n", "is not valid YAML"),
        ("name: x\nlayout: random\nmin_spacing: ${nowhere}\n", "is not valid YAML"),
        # Before: list(5.0) raised TypeError.
        (TWO.replace("[test, straight]", "5.0"), "controllers must be"),
        # Before: torch.tensor('abc') raised TypeError / ValueError.
        (TWO + "half_sizes: abc\n", "half_sizes must be"),
        (TWO + "half_sizes: [0.1, .nan]\n", "half_sizes must be"),
        # Before: [test] * 10**12 raised MemoryError / OverflowError.
        ("name: x\nlayout: random\nn_navigators: 1000000000000\nn_adversaries: 0\n", r"x\.n_navigators"),
        ("name: x\nlayout: adversarial\nn_adversaries: 100000000\n", r"x\.n_adversaries.*fit the arena"),
        # Before: an unhashable paradigm raised TypeError in `paradigm not in PARADIGMS`.
        (
            TWO.replace(
                "starts: [[-2.0, 0.0, 0.0], [2.0, 0.5, 3.1416]]", "starts: [[0, -3, 0], [1, 1, 0], [2, 2, 0]]"
            )
            .replace("goals: [[2.0, 0.0], [-2.0, 0.5]]", "goals: [[0, 3]]\nparadigm: [chasing]")
            .replace("[test, straight]", "[test, still, still]"),
            "paradigm",
        ),
    ],
)
def test_bad_scenario_files_give_config_errors(tmp_path, text, match):
    with pytest.raises(ConfigError, match=match):
        load_scenario(write(tmp_path, text))


def test_explicit_start_on_an_obstacle_fails_before_any_episode(tmp_path):
    # Before: check_placement ignored env.arena.obstacles, and the env's reset raised a ValueError
    # (not a ConfigError: a traceback from navrl-eval) after the earlier cells had run.
    base = to_eval_config(load("eval.yaml", ["controllers=[straight]", "episodes=2"]))
    arena = dataclasses.replace(base.env.arena, obstacles=[BoxObstacle(x=2.0, y=0.3, half_x=0.3, half_y=0.3)])
    cfg = dataclasses.replace(
        base, env=dataclasses.replace(base.env, arena=arena), scenarios=[write(tmp_path, TWO)]
    )
    sc = load_scenario(cfg.scenarios[0])
    with pytest.raises(ConfigError, match=r"agents \[1\] start on an obstacle"):
        check_placement(sc, cfg.env, cfg.tau)
    with pytest.raises(ConfigError, match="obstacle"):
        preflight(cfg)
    check_placement(sc, base.env, base.tau)  # without the obstacle it is fine


def test_obstacle_angle_must_be_finite():
    # Before: a NaN obstacle angle passed validation and every scan that saw it read NaN.
    with pytest.raises(ConfigError, match=r"env\.arena\.obstacles\[0\]\.angle"):
        to_eval_config(load("eval.yaml", ["env.arena.obstacles=[{x: 1, y: 1, angle: nan}]"]))


def test_nan_min_spacing_loads_then_fails_validation_naming_it(tmp_path):
    # Before (found by the 10k run): the agent-count bound computed int(NaN) -> ValueError.
    sc = load_scenario(write(tmp_path, "name: x\nlayout: adversarial\nmin_spacing: .nan\nn_adversaries: 3\n"))
    with pytest.raises(ConfigError, match=r"scenario\.min_spacing=nan"):
        validate_scenario(sc.config, EnvConfig())
