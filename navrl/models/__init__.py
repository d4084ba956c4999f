"""Policies and value functions: the paper's conv LIDAR navigator (Fig. 2), the adversaries' nets,
per-paradigm routing, and builders that read every shape from the env's specs.

This package imports torch, torchrl, tensordict and navrl.config only (never navrl.game or navrl.sim).
"""

from __future__ import annotations

from navrl.config.model_schema import ModelConfig, validate_model
from navrl.models.adversary import (
    AdversaryActorNet,
    AdversaryConv,
    AdversaryCriticNet,
    AdversaryMLP,
    PerParadigm,
    make_adversary_trunk,
)
from navrl.models.builders import (
    action_box,
    lidar_range,
    make_adversary_actor,
    make_adversary_critic,
    make_navigator_actor,
    make_navigator_critic,
    n_paradigms_of,
)
from navrl.models.heads import GaussianHead, ValueHead
from navrl.models.navigator import (
    LidarEncoder,
    NavigatorActorNet,
    NavigatorCriticNet,
    conv_out_len,
    lidar_features,
    normalise_scan,
)

__all__ = [
    "AdversaryActorNet",
    "AdversaryConv",
    "AdversaryCriticNet",
    "AdversaryMLP",
    "GaussianHead",
    "LidarEncoder",
    "ModelConfig",
    "NavigatorActorNet",
    "NavigatorCriticNet",
    "PerParadigm",
    "ValueHead",
    "action_box",
    "conv_out_len",
    "lidar_features",
    "lidar_range",
    "make_adversary_actor",
    "make_adversary_critic",
    "make_adversary_trunk",
    "make_navigator_actor",
    "make_navigator_critic",
    "n_paradigms_of",
    "normalise_scan",
    "validate_model",
]
