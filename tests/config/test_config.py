"""Config: Hydra YAML and the Python schema agree; invalid values fail with a clear message."""

from __future__ import annotations

from dataclasses import asdict

import pytest

import navrl
from navrl.config import CONF_DIR, ConfigError, EnvConfig, GameConfig, load, to_game_config
from tests.conftest import make_env, place

SCENARIOS = sorted(p.stem for p in (CONF_DIR / "scenario").glob("*.yaml"))


def test_env_yaml_equals_schema_defaults():
    cfg = to_game_config(load("game.yaml"))
    assert asdict(cfg.env) == asdict(EnvConfig())


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_every_scenario_yaml_composes_and_validates(scenario):
    cfg = to_game_config(load("game.yaml", [f"scenario={scenario}"]))
    assert cfg.scenario.name == scenario


def test_hydra_overrides_and_python_overrides_agree():
    via_hydra = to_game_config(
        load("conf/game.yaml", ["scenario=crossing", "env.lidar.n_beams=90", "scenario.tau=0.25"])
    )
    via_python = navrl.make_env("crossing", num_envs=64, n_beams=90, tau=0.25).cfg
    assert asdict(via_hydra) == asdict(via_python)


def test_wrong_type_and_unknown_key_in_yaml_overrides():
    # The schema sits in each group's defaults list, so Hydra itself rejects a wrong type.
    with pytest.raises(Exception, match=r"env\.lidar\.n_beams"):
        load("game.yaml", ["env.lidar.n_beams=many"])
    with pytest.raises(ConfigError, match="n_beams"):
        make_env("chasing", n_beams="many")
    with pytest.raises(Exception, match="wheels"):
        load("game.yaml", ["env.wheels=4"])


def test_missing_config_file_is_named():
    with pytest.raises(FileNotFoundError, match=r"nope\.yaml"):
        load("nope.yaml")


def test_obstacles_from_config_are_seen_by_lidar_and_block_spawns():
    env = make_env(
        "chasing",
        num_envs=1,
        obstacles=[{"x": 0.0, "y": 0.0, "half_x": 0.5, "half_y": 0.5, "angle": 0.0}],
    )
    far = [[-8.0, 8.0, 0.0], [-8.0, -8.0, 0.0], [8.0, -8.0, 0.0]]
    td = place(env, [[-2.0, 0.0, 0.0], *far], [[-2.0, 5.0]])
    assert td["navigator", "observation", "lidar"][0, 0, 0, 0].item() == pytest.approx(1.5, abs=1e-5)
    with pytest.raises(ValueError, match="overlaps"):
        place(env, [[0.2, 0.0, 0.0], *far], [[-2.0, 5.0]])
    many = make_env(
        "mixed",
        num_envs=64,
        seed=0,
        obstacles=[{"x": 0.0, "y": 0.0, "half_x": 2.0, "half_y": 2.0, "angle": 0.3}],
    )
    contacts = many.world.contacts(many.reset()["state", "pose"], many.reset()["state", "half_size"])
    assert not contacts.static.any()


def test_obstacle_outside_arena_rejected():
    with pytest.raises(ConfigError, match=r"env.arena.obstacles\[0\].x=30.0"):
        navrl.config.apply_overrides(GameConfig(), {"obstacles": [{"x": 30.0}]})


def test_a_loaded_config_is_validated_once_and_a_changed_copy_again(monkeypatch):
    import dataclasses

    import navrl.config.train_schema as train_schema
    from navrl.config import to_train_config

    cfg = to_train_config(load("train.yaml", ["env.compile=false"]))
    calls = []
    monkeypatch.setattr(train_schema, "validate_devices", lambda c: calls.append(c))
    assert train_schema.validate_train(cfg) is cfg and calls == []  # passed at load: not re-run
    game = cfg.game()
    assert train_schema.is_validated(game, train_schema.validate)  # derived unchanged: no re-check
    with pytest.raises(ConfigError, match="iterations"):
        train_schema.validate_train(dataclasses.replace(cfg, iterations=0))
    assert len(calls) == 1


def test_the_config_layer_imports_nothing_above_it():
    import subprocess
    import sys

    code = (
        "import sys, navrl.config, navrl.config.study_schema as s, navrl.config.eval_schema, "
        "navrl.config.deploy_schema;"
        "s.check_sweep({'tau': [0.0, 1.0]});"
        "above = sorted(m for m in sys.modules if m.startswith('navrl.') and not m.startswith("
        "('navrl.config', 'navrl.curriculum')));"
        "print(above); assert not above"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stdout + out.stderr[-2000:]


# The LIDAR's cull switches choose how readings are computed, never what they are (bit for bit:
# tests/sim/test_lidar_cull.py), so a shipped run's config may carry older thresholds.
_LIDAR_SPEED_KEYS = (
    "cull",
    "cull_compiled_min_pairs",
    "cull_eager_min_pairs",
    "cull_compiled_rays",
    "cull_compiled_rays_min_pairs",
)


def same_run(shipped, composed) -> bool:
    """Whether a shipped run's TrainConfig is ``composed`` but for its name, resume path and the
    LIDAR's speed-only keys."""
    import dataclasses

    lidar = dataclasses.replace(
        shipped.env.lidar, **{key: getattr(composed.env.lidar, key) for key in _LIDAR_SPEED_KEYS}
    )
    env = dataclasses.replace(shipped.env, lidar=lidar)
    return dataclasses.replace(shipped, name=composed.name, resume=composed.resume, env=env) == composed


@pytest.mark.parametrize("name", ["navrl_robust_long", "navrl_sigmoid"])
def test_shipped_robust_long_is_what_its_documented_command_composes(name):
    """navrl/pretrained/README.md: `navrl-train experiment=robust_long schedule=sigmoid seed=2`
    reproduces navrl_robust_long (shipped as navrl_sigmoid too, the median sigmoid seed); its
    shipped config (the run's resolved one) must be that command's, but for the run's name and
    its resume path (and the LIDAR's speed-only keys)."""

    from navrl.config import to_train_config
    from navrl.training.pretrained import load_policy

    _, shipped = load_policy(name)
    composed = to_train_config(load("train.yaml", ["experiment=robust_long", "schedule=sigmoid", "seed=2"]))
    assert composed.env.opponents.pool_fraction == 0.2 and composed.scene_rows.envs == 8
    assert "walker" in composed.env.opponents.strategies
    assert same_run(shipped, composed)


def test_robust_fast_is_robust_long_with_two_epochs():
    """experiment=robust_fast (the measured fast variant) differs from robust_long only in algo.epochs."""
    import dataclasses

    from navrl.config import to_train_config

    fast = to_train_config(load("train.yaml", ["experiment=robust_fast", "schedule=linear", "seed=1"]))
    long = to_train_config(load("train.yaml", ["experiment=robust_long", "schedule=linear", "seed=1"]))
    assert (fast.algo.epochs, long.algo.epochs) == (2, 3)
    assert dataclasses.replace(fast, name=long.name, algo=long.algo) == long


def test_adaptive_clock_keys_are_validated_at_load():
    from navrl.config import to_train_config

    cfg = to_train_config(load("train.yaml", ["schedule=adaptive", "schedule.min_pace=0.5"]))
    assert (cfg.schedule.min_success, cfg.schedule.min_pace) == (0.5, 0.5)
    with pytest.raises(ConfigError, match=r"schedule.min_pace=1.5.*\[0, 1\]"):
        to_train_config(load("train.yaml", ["schedule=adaptive", "schedule.min_pace=1.5"]))
    progress = to_train_config(load("train.yaml", ["schedule=progress"])).schedule
    assert (progress.gate, progress.slow_smoothing, progress.max_progress, progress.min_pace) == (
        "progress",
        0.98,
        0.05,
        0.5,
    )
    for override, message in (
        ("schedule.gate=slope", r"schedule\.gate='slope'.*level"),
        ("schedule.slow_smoothing=0.8", r"schedule\.slow_smoothing=0.8.*\(0\.9, 1\)"),
        ("schedule.max_progress=2", r"schedule\.max_progress=2"),
    ):
        with pytest.raises(ConfigError, match=message):
            to_train_config(load("train.yaml", ["schedule=progress", override]))


def test_robust_dagger_is_the_measured_distillation_command():
    """experiment=robust_dagger composes what session 33's dagger_dense run was given on the
    command line: dagger_scene's overrides (docs/results/robust/screens_s33/dagger_scene/run/
    overrides.yaml) and the denser self-play rows, with session 34's ring crossings and floor,
    session 35's scene teacher and sessions 37-38's fresh student."""
    import dataclasses
    from pathlib import Path

    from omegaconf import OmegaConf

    from navrl.config import to_train_config

    root = Path(__file__).resolve().parents[2]
    measured = OmegaConf.load(root / "docs/results/robust/screens_s33/dagger_scene/run/overrides.yaml")
    overrides = [o for o in measured if not o.startswith(("hydra.", "seed="))]
    dense = ["scene_rows.envs=16", "scene_rows.navigators=8", "scene_rows.wall_margin=5.0"]
    # Session 34's additions: ring crossings in the self-play rows, a scene floor on selection.
    rings = ["scene_rows.ring_share=0.5", "validation.every=10", "validation.scene_floor=0.98"]
    # Session 35's: the self-play rows labelled by the policy that holds circle 99.7%.
    scene = ["teacher.scene=docs/results/robust/policies/robust_pool_seed0_selected.pt"]
    # Sessions 37-38's: a fresh navigator taught by session 33's iterated specialists, the
    # self-play labels 40% of each replay minibatch.
    spec2 = "docs/results/robust/policies/robust_spec2_"
    replaced = ("teacher.routes.pursuit=", "teacher.routes.lead=")
    overrides = [o for o in overrides if not o.startswith(replaced)]
    fresh = [
        "init_actors=[adversary]",
        f"teacher.routes.pursuit={spec2}pursuit.pt",
        f"teacher.routes.lead={spec2}lead.pt",
        "teacher.scene_share=0.4",
    ]
    by_hand = to_train_config(load("train.yaml", [*overrides, *dense, *rings, *scene, *fresh, "seed=0"]))
    experiment = to_train_config(load("train.yaml", ["experiment=robust_dagger", "seed=0"]))
    assert experiment.teacher.mode == "imitate" and (root / experiment.teacher.scene).is_file()
    assert dataclasses.replace(experiment, name=by_hand.name) == by_hand
    for name in experiment.teacher.routes.values():
        assert name is None or name == "navrl_robust_long" or (root / name).is_file()


def test_shipped_robust_dagger_is_what_its_documented_command_composes():
    """navrl/pretrained/README.md: `navrl-train experiment=robust_dagger seed=0` reproduces
    navrl_robust_dagger; its shipped config (the run's resolved one) must be that command's, but
    for the run's name and its resume path (and the LIDAR's speed-only keys)."""

    from navrl.config import to_train_config
    from navrl.training.pretrained import load_policy

    _, shipped = load_policy("navrl_robust_dagger")
    composed = to_train_config(load("train.yaml", ["experiment=robust_dagger", "seed=0"]))
    assert composed.scene_rows.ring_share == 0.5 and composed.validation.scene_floor == 0.98
    assert same_run(shipped, composed)
