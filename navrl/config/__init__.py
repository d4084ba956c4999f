"""Config loading: Hydra YAML -> typed dataclass -> ``validate()``, with or without ``@hydra.main``."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from hydra import compose, initialize_config_dir
from hydra.core.config_store import ConfigStore
from hydra.core.global_hydra import GlobalHydra
from omegaconf import DictConfig, OmegaConf

from navrl.config.controller_schema import (
    CADRLConfig,
    ClairvoyantConfig,
    LidarPlannerConfig,
    OracleConfig,
    ORCAConfig,
    StraightConfig,
)
from navrl.config.model_schema import ModelConfig
from navrl.config.schema import (
    LAYOUTS,
    PARADIGMS,
    ConfigError,
    EnvConfig,
    GameConfig,
    ScenarioConfig,
    leaf_paths,
    validate,
)
from navrl.config.train_schema import (
    AlgoConfig,
    CollectorConfig,
    LoggerConfig,
    ScheduleConfig,
    TrainConfig,
    validate_train,
)

__all__ = [
    "CONF_DIR",
    "LAYOUTS",
    "PARADIGMS",
    "ConfigError",
    "EnvConfig",
    "GameConfig",
    "ScenarioConfig",
    "apply_overrides",
    "load",
    "register_configs",
    "to_game_config",
    "to_train_config",
    "validate",
]

CONF_DIR = Path(os.environ.get("NAVRL_CONF_DIR", Path(__file__).resolve().parents[2] / "conf"))


def register_configs() -> None:
    """Registers each group's schema in Hydra's ConfigStore as ``<group>_schema``."""
    cs = ConfigStore.instance()
    cs.store(group="env", name="env_schema", node=EnvConfig)
    cs.store(group="scenario", name="scenario_schema", node=ScenarioConfig)
    cs.store(group="schedule", name="schedule_schema", node=ScheduleConfig)
    cs.store(group="algo", name="algo_schema", node=AlgoConfig)
    cs.store(group="model", name="model_schema", node=ModelConfig)
    cs.store(group="collector", name="collector_schema", node=CollectorConfig)
    cs.store(group="logger", name="logger_schema", node=LoggerConfig)
    cs.store(group="controller", name="straight_schema", node=StraightConfig)
    cs.store(group="controller", name="oracle_schema", node=OracleConfig)
    cs.store(group="controller", name="lidar_planner_schema", node=LidarPlannerConfig)
    cs.store(group="controller", name="clairvoyant_schema", node=ClairvoyantConfig)
    cs.store(group="controller", name="orca_schema", node=ORCAConfig)
    cs.store(group="controller", name="cadrl_schema", node=CADRLConfig)
    cs.store(name="game_schema", node=GameConfig)


register_configs()


def _resolve_config_path(path: str | os.PathLike) -> Path:
    p = Path(path)
    for candidate in (p, CONF_DIR.parent / p, CONF_DIR / p.name):
        if candidate.is_file():
            return candidate.resolve()
    raise FileNotFoundError(f"config file {str(path)!r} not found (looked under {CONF_DIR})")


def load(path: str | os.PathLike, overrides: list[str] | None = None) -> DictConfig:
    """Composes a Hydra config file with command-line style overrides, outside ``@hydra.main``."""
    file = _resolve_config_path(path)
    if GlobalHydra.instance().is_initialized():
        GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(file.parent), version_base=None):
        return compose(config_name=file.stem, overrides=list(overrides or []))


def to_game_config(cfg: DictConfig | dict) -> GameConfig:
    """Turns a composed config (its env/scenario/num_envs/device/seed keys) into a GameConfig."""
    schema = OmegaConf.structured(GameConfig)
    try:  # reading the values and to_object too: they resolve ${...} and find ??? values
        wanted = {k: cfg[k] for k in ("env", "scenario", "num_envs", "device", "seed") if k in cfg}
        merged = OmegaConf.to_object(OmegaConf.merge(schema, wanted))
    except Exception as err:  # omegaconf raises several types; all mean "bad key, type or value"
        raise ConfigError(f"invalid config: {err}") from err
    return validate(merged)


def to_train_config(cfg: DictConfig | dict) -> TrainConfig:
    """Turns a composed ``conf/train.yaml`` into a validated TrainConfig."""
    schema = OmegaConf.structured(TrainConfig)
    try:  # reading the items and to_object too: they resolve ${...} and find ??? values
        wanted = {k: v for k, v in cfg.items() if k != "hydra"}
        merged = OmegaConf.to_object(OmegaConf.merge(schema, wanted))
    except Exception as err:
        raise ConfigError(f"invalid config: {err}") from err
    return validate_train(merged)


def _resolve_key(key: str, paths: list[str]) -> str:
    if key in paths:
        return key
    matches = [p for p in paths if p.split(".")[-1] == key or p.endswith("." + key)]
    if len(matches) == 1:
        return matches[0]
    if not matches:
        raise ConfigError(f"unknown config key {key!r}; known keys: {', '.join(paths)}")
    raise ConfigError(f"ambiguous config key {key!r}: use one of {matches}")


def apply_overrides(cfg: GameConfig, overrides: dict[str, Any]) -> GameConfig:
    """Returns a validated copy of ``cfg`` with ``{key: value}`` applied.

    A key is a dotted path (``env.lidar.n_beams``) or an unambiguous leaf name (``n_beams``).
    """
    node = OmegaConf.structured(cfg)
    paths = leaf_paths(cfg)
    for key, value in overrides.items():
        path = _resolve_key(key, paths)
        nested: Any = value
        for part in reversed(path.split(".")):
            nested = {part: nested}
        try:
            node = OmegaConf.merge(node, nested)
        except Exception as err:
            raise ConfigError(f"invalid config value {path}={value!r}: {err}") from err
    try:
        return validate(OmegaConf.to_object(node))
    except ConfigError:
        raise
    except Exception as err:  # an interpolation or ??? among the values
        raise ConfigError(f"invalid config: {err}") from err
