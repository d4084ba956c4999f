"""Shared test helpers."""

from __future__ import annotations

import os

import pytest
import torch
from tensordict import TensorDict

import navrl

os.environ.setdefault("WANDB_MODE", "offline")


def make_env(scenario: str = "mixed", **kwargs):
    """navrl.make_env with the eager step unless a test asks for ``compile=True``.

    Tests build many small envs of different shapes; compiling each would only cost time (the
    compiled step is checked against the eager one in its own test).
    """
    kwargs.setdefault("compile", False)
    return navrl.make_env(scenario, **kwargs)


def place(env, pose, goal, half_size=None):
    """Resets ``env`` with explicit poses [B,N,3], goals [B,K,2] (and half sizes [B,N])."""
    b = env.batch_size[0]
    state = {
        "pose": torch.as_tensor(pose, dtype=torch.float32).expand(b, -1, -1).clone(),
        "goal": torch.as_tensor(goal, dtype=torch.float32).expand(b, -1, -1).clone(),
    }
    if half_size is not None:
        state["half_size"] = torch.as_tensor(half_size, dtype=torch.float32).expand(b, -1).clone()
    return env.reset(TensorDict({"state": TensorDict(state, [b])}, [b]))


def act(env, td, navigator, adversary=None):
    """Steps ``env`` with the given commands (broadcast to [B, A, 2]); returns td['next']."""
    td = td.clone()
    nav_shape = env.full_action_spec["navigator", "action"].shape
    td["navigator", "action"] = torch.as_tensor(navigator, dtype=torch.float32).expand(nav_shape).clone()
    if env.n_adversaries:
        adv_shape = env.full_action_spec["adversary", "action"].shape
        adversary = [0.0, 0.0] if adversary is None else adversary
        td["adversary", "action"] = torch.as_tensor(adversary, dtype=torch.float32).expand(adv_shape).clone()
    return env.step(td)["next"]


@pytest.fixture
def far_adversaries():
    """Three adversaries parked far from everything (pose rows for agents 1..3)."""
    return [[-8.0, 8.0, 0.0], [-8.0, -8.0, 0.0], [8.0, -8.0, 0.0]]
