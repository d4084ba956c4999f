"""Baseline controllers by name: ``make_controller("orca", game_cfg, time_horizon=3.0)``.

Each name has a typed config (``navrl/config/controller_schema.py``) whose values come from
``conf/controller/<name>.yaml`` when that file exists (a source checkout), else from the
dataclass defaults plus the name's preset; keyword options override either.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from omegaconf import OmegaConf
from tensordict.nn import TensorDictModuleBase

from navrl.config.controller_schema import (
    CELL_ONLY_CONTROLLERS,
    CADRLConfig,
    ClairvoyantConfig,
    LidarPlannerConfig,
    OracleConfig,
    ORCAConfig,
    StraightConfig,
    validate_cadrl,
    validate_clairvoyant,
    validate_lidar_planner,
    validate_oracle,
    validate_orca,
    validate_straight,
)
from navrl.config.schema import ConfigError, EnvConfig, GameConfig


def _straight(env: EnvConfig, cfg: StraightConfig) -> TensorDictModuleBase:
    from navrl.baselines.straight import straight_controller

    lim = env.limits
    return straight_controller(
        v_max=lim.navigator_v_max, omega_max=lim.navigator_omega_max, heading_gain=cfg.heading_gain
    )


def _orca(env: EnvConfig, cfg: ORCAConfig) -> TensorDictModuleBase:
    from navrl.baselines.orca import orca_controller

    return orca_controller(env, cfg)


def _oracle(env: EnvConfig, cfg: OracleConfig) -> TensorDictModuleBase:
    from navrl.baselines.oracle import oracle_controller

    return oracle_controller(env, cfg)


def _lidar_planner(env: EnvConfig, cfg: LidarPlannerConfig) -> TensorDictModuleBase:
    from navrl.baselines.lidar_planner import lidar_planner_controller

    return lidar_planner_controller(env, cfg)


def _clairvoyant(env: EnvConfig, cfg: ClairvoyantConfig) -> TensorDictModuleBase:
    from navrl.baselines.clairvoyant import clairvoyant_controller

    return clairvoyant_controller(env, cfg)


def _cadrl(env: EnvConfig, cfg: CADRLConfig) -> TensorDictModuleBase:
    from navrl.baselines.cadrl import cadrl_controller

    return cadrl_controller(env, cfg)


@dataclass(frozen=True)
class ControllerSpec:
    """A controller's config type, its preset over the dataclass defaults, validator and builder."""

    config: type
    validate: Callable[[Any], Any]
    build: Callable[[EnvConfig, Any], TensorDictModuleBase]
    preset: dict[str, Any] = field(default_factory=dict)


CONTROLLERS: dict[str, ControllerSpec] = {
    "straight": ControllerSpec(StraightConfig, validate_straight, _straight),
    "orca": ControllerSpec(ORCAConfig, validate_orca, _orca),
    "orca_authors": ControllerSpec(
        ORCAConfig, validate_orca, _orca, {"name": "orca_authors", "heading": "direct"}
    ),
    "cadrl": ControllerSpec(CADRLConfig, validate_cadrl, _cadrl),
    "oracle": ControllerSpec(OracleConfig, validate_oracle, _oracle),
    "oracle_lidar_range": ControllerSpec(
        OracleConfig, validate_oracle, _oracle, {"name": "oracle_lidar_range", "sensing": "lidar_range"}
    ),
    "lidar_planner": ControllerSpec(LidarPlannerConfig, validate_lidar_planner, _lidar_planner),
    "lidar_guard": ControllerSpec(
        LidarPlannerConfig,
        validate_lidar_planner,
        _lidar_planner,
        {"name": "lidar_guard", "guide": "navrl_robust_dagger", "guide_override": "safe"},
    ),
    "clairvoyant": ControllerSpec(ClairvoyantConfig, validate_clairvoyant, _clairvoyant),
}
CELL_ONLY = CELL_ONLY_CONTROLLERS


def _check_name(name: str) -> ControllerSpec:
    if name not in CONTROLLERS:
        raise ValueError(f"unknown controller {name!r}; available: {', '.join(sorted(CONTROLLERS))}")
    return CONTROLLERS[name]


def controller_config(name: str, **options: Any) -> Any:
    """The validated config dataclass of controller ``name`` with ``options`` applied."""
    from navrl.config import CONF_DIR

    spec = _check_name(name)
    node = OmegaConf.merge(OmegaConf.structured(spec.config), spec.preset)
    path = CONF_DIR / "controller" / f"{name}.yaml"
    if path.is_file():
        values = OmegaConf.load(path)
        values.pop("defaults", None)
        node = OmegaConf.merge(node, values)
    allowed = [k for k in node if k != "name"]
    unknown = [k for k in options if k not in allowed]
    if unknown:
        raise ConfigError(f"unknown option(s) {unknown} for controller {name!r}; allowed: {allowed}")
    try:
        node = OmegaConf.merge(node, options)
    except Exception as err:  # omegaconf raises several types; all mean "bad type"
        raise ConfigError(f"invalid option for controller {name!r}: {err}") from err
    return spec.validate(OmegaConf.to_object(node))


def make_controller(name: str, game_cfg: GameConfig | EnvConfig, **options: Any) -> TensorDictModuleBase:
    """A TensorDictModule writing ``("navigator", "action")`` ``[*B, K, 2]`` (v m/s, omega rad/s).

    ``name``: straight, orca, orca_authors, cadrl, oracle (a privileged planner: a ceiling),
    oracle_lidar_range (the same planner seeing adversaries only within the LIDAR's range),
    lidar_planner (the same planner on the robot's own LIDAR), lidar_guard (it guarding the
    shipped navrl_robust_dagger: that policy's command unless a safe one scores far better),
    clairvoyant (a rollout planner over the game itself; evaluation cells bind it to their
    adversaries, see :data:`CELL_ONLY`).
    ``game_cfg``: the env's GameConfig (or its EnvConfig), for dt and command limits.
    ``options``: that controller's config keys.
    """
    spec = _check_name(name)
    env = game_cfg.env if isinstance(game_cfg, GameConfig) else game_cfg
    if not isinstance(env, EnvConfig):
        raise TypeError(f"game_cfg must be a GameConfig or EnvConfig, got {type(game_cfg).__name__}")
    return spec.build(env, controller_config(name, **options))


def available_controllers() -> list[str]:
    """Names accepted by :func:`make_controller`."""
    return sorted(CONTROLLERS)
