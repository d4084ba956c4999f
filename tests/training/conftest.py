"""Tiny training configs."""

from __future__ import annotations

import pytest

from navrl.config import load, to_train_config

TINY = [
    "iterations=2",
    "collector.envs_per_worker=6",
    "algo.horizon=16",
    "algo.minibatch_size=32",
    "eval_episodes=4",
    "env.compile=false",
    "env.max_steps=40",
    "logger=none",
]


def tiny_config(*overrides: str):
    """A TrainConfig that trains in seconds."""
    return to_train_config(load("train.yaml", [*TINY, *overrides]))


@pytest.fixture
def tiny():
    return tiny_config
