"""Envs shared by the model tests (built once per session: only their specs and a reset are used)."""

from __future__ import annotations

import pytest

from tests.conftest import make_env


@pytest.fixture(scope="session")
def mixed_env():
    """1 navigator + 3 adversaries, 4 rows cycling chasing/blocking/crossing/chasing."""
    return make_env("mixed", num_envs=4, seed=0)


@pytest.fixture(scope="session")
def swap6_env():
    """6 navigators, no adversary group."""
    return make_env("swap6", num_envs=2, seed=0)
