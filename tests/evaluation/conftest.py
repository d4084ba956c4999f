"""A tiny learned policy saved the way Trainer.export_policy / ship() write policy.pt."""

from __future__ import annotations

import dataclasses

import pytest

from navrl.config import load, to_train_config
from navrl.config.schema import PARADIGMS
from navrl.game import NavigationGame
from navrl.models.builders import make_adversary_actor, make_navigator_actor
from navrl.training.checkpoint import save_checkpoint
from navrl.training.loop import config_dict

TINY_MODEL = ["model.conv_channels=4", "model.lidar_fc=8", "model.hidden=8", "model.adversary_hidden=8"]


def save_tiny_policy(path, *overrides: str):
    """Writes a randomly initialised navigator + adversary policy.pt (the export format) to ``path``."""
    cfg = to_train_config(load("train.yaml", ["env.compile=false", "logger=none", *TINY_MODEL, *overrides]))
    probe = NavigationGame(dataclasses.replace(cfg.game(), num_envs=1))
    obs, act = probe.full_observation_spec, probe.full_action_spec
    actors = {"navigator_actor": make_navigator_actor(obs, act, cfg.model)}
    if probe.n_adversaries:
        actors["adversary_actor"] = make_adversary_actor(obs, act, cfg.model, len(PARADIGMS))
    modules = {name: m.state_dict() for name, m in actors.items()}
    return save_checkpoint(path, {"modules": modules, "config": config_dict(cfg), "tau": 1.0})


@pytest.fixture(scope="session")
def tiny_policy(tmp_path_factory):
    """Path of a tiny policy.pt with both actors."""
    return save_tiny_policy(tmp_path_factory.mktemp("policy") / "tiny.pt")


# Two robots swapping places, one run by the controller under test.
TWO_ROBOTS = """
name: two
layout: explicit
starts: [[-2.0, 0.0, 0.0], [2.0, 0.5, 3.1416]]
goals: [[2.0, 0.0], [-2.0, 0.5]]
controllers: [test, straight]
"""
