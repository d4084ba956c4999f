"""ModelConfig: the authors' defaults and validation errors that name the key."""

from __future__ import annotations

import math

import pytest

from navrl.config.model_schema import ModelConfig, validate_model
from navrl.config.schema import ConfigError
from navrl.models import make_navigator_actor


def test_defaults_are_the_authors_constants():
    cfg = ModelConfig()
    trunk = (cfg.conv_channels, cfg.conv1_kernel, cfg.conv1_stride, cfg.conv1_padding)
    assert trunk == (32, 5, 2, 1)
    assert (cfg.conv2_kernel, cfg.conv2_stride, cfg.conv2_padding) == (3, 2, 1)
    assert (cfg.lidar_fc, cfg.hidden, cfg.init_log_std) == (256, 128, 0.0)
    assert (cfg.adversary_network, cfg.adversary_hidden) == ("mlp", 128)
    assert validate_model(cfg) is cfg


def test_error_message_format():
    with pytest.raises(ConfigError) as err:
        validate_model(ModelConfig(hidden=0))
    assert str(err.value) == "invalid config value model.hidden=0: allowed an integer >= 1"


@pytest.mark.parametrize(
    ("field", "value", "allowed"),
    [
        ("conv_channels", 2.5, "an integer >= 1"),
        ("conv1_kernel", 0, "an integer >= 1"),
        ("conv2_stride", -1, "an integer >= 1"),
        ("lidar_fc", True, "an integer >= 1"),
        ("adversary_hidden", 0, "an integer >= 1"),
        ("adversary_layers", 0, "an integer >= 1"),
        ("conv1_padding", -1, "an integer >= 0"),
        ("init_log_std", math.nan, "a number in [-10.0, 5.0]"),
        ("conv_channels_last", "yes", "true or false"),
        ("init_log_std", 7.0, "a number in [-10.0, 5.0]"),
        ("adversary_network", "gru", "one of ['mlp', 'conv']"),
    ],
)
def test_invalid_values_name_the_key(field, value, allowed):
    with pytest.raises(ConfigError, match=rf"model\.{field}=") as err:
        validate_model(ModelConfig(**{field: value}))
    assert str(err.value).endswith(f"allowed {allowed}")


def test_prefix_is_used():
    with pytest.raises(ConfigError, match=r"invalid config value policy\.conv2_kernel=0"):
        validate_model(ModelConfig(conv2_kernel=0), prefix="policy")


def test_builder_validates_before_building(mixed_env):
    with pytest.raises(ConfigError, match=r"model\.lidar_fc=0"):
        make_navigator_actor(
            mixed_env.full_observation_spec, mixed_env.full_action_spec, ModelConfig(lidar_fc=0)
        )
