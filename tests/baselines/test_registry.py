"""The controller registry and the controller configs."""

from __future__ import annotations

import dataclasses

import pytest
from omegaconf import OmegaConf
from tensordict.nn import TensorDictModuleBase

from navrl.baselines import CONTROLLERS, available_controllers, controller_config, make_controller
from navrl.config import ConfigError, load
from navrl.config.controller_schema import CADRLConfig, ORCAConfig, StraightConfig
from navrl.config.schema import GameConfig


def test_names():
    names = ["cadrl", "clairvoyant", "lidar_guard", "lidar_planner", "oracle", "oracle_lidar_range", "orca"]
    names.append("orca_authors")
    names.append("straight")
    assert available_controllers() == names


def test_unknown_name_lists_the_available_ones():
    with pytest.raises(
        ValueError,
        match=r"unknown controller .rvo.*cadrl, clairvoyant, lidar_guard, lidar_planner, oracle, oracle_",
    ):
        make_controller("rvo", GameConfig())


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
def test_each_name_builds_a_module_writing_the_navigator_action(name):
    ctrl = make_controller(name, GameConfig())
    assert isinstance(ctrl, TensorDictModuleBase)
    assert ctrl.out_keys == [("navigator", "action")]


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
def test_yaml_equals_dataclass_defaults_plus_preset(name):
    spec = CONTROLLERS[name]
    from_yaml = controller_config(name)
    assert dataclasses.asdict(from_yaml) == dataclasses.asdict(spec.config(**spec.preset))


def test_authors_variant_sets_the_heading_directly():
    assert controller_config("orca_authors").heading == "direct"
    assert controller_config("orca").heading == "controller"


def test_options_override_and_are_validated():
    assert controller_config("orca", time_horizon=3.0).time_horizon == 3.0
    with pytest.raises(ConfigError, match=r"controller\.time_horizon=-1\.0"):
        controller_config("orca", time_horizon=-1.0)
    with pytest.raises(ConfigError, match=r"controller\.heading='sideways'.*controller.*direct"):
        controller_config("orca", heading="sideways")
    with pytest.raises(ConfigError, match=r"controller\.max_others=20.*\[1, 19\]"):
        controller_config("cadrl", max_others=20)
    with pytest.raises(ConfigError, match=r"controller\.sorting"):
        controller_config("cadrl", sorting="random")
    with pytest.raises(ConfigError, match=r"unknown option\(s\) \['gain'\].*heading_gain"):
        controller_config("straight", gain=1.0)


def test_missing_cadrl_weights_file_is_a_clear_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="GA3C-CADRL weights not found"):
        make_controller("cadrl", GameConfig(), weights=str(tmp_path / "none.npz"))


@pytest.mark.parametrize(
    ("name", "schema"), [("straight", StraightConfig), ("orca", ORCAConfig), ("cadrl", CADRLConfig)]
)
def test_hydra_composes_the_controller_group_with_its_schema(name, schema):
    cfg = load("train.yaml", [f"+controller={name}"])
    obj = OmegaConf.to_object(cfg.controller)
    assert isinstance(obj, schema)
    assert dataclasses.asdict(obj) == dataclasses.asdict(controller_config(name))
