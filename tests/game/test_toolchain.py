"""No compiler, no failure: without a C++ toolchain the env steps eagerly after one warning."""

from __future__ import annotations

import os
import subprocess
import sys
import sysconfig
import warnings
from pathlib import Path

import pytest

from navrl.config.schema import EnvConfig, GameConfig
from navrl.game import NavigationGame, toolchain
from navrl.training.checkpoint import load_checkpoint

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def fresh_probe(monkeypatch):
    """The probe's cache and warned flag reset around the test (it is cached per process)."""
    toolchain.compile_blocker.cache_clear()
    monkeypatch.setattr(toolchain, "_warned", False)
    yield
    toolchain.compile_blocker.cache_clear()


def test_missing_compiler_is_named(fresh_probe, monkeypatch, tmp_path):
    monkeypatch.setenv("CXX", str(tmp_path / "no-such-g++"))
    reason = toolchain.compile_blocker("cpu")
    assert reason is not None and "no working C++ compiler" in reason and "no-such-g++" in reason


def test_missing_python_headers_are_named(fresh_probe, monkeypatch, tmp_path):
    monkeypatch.setenv("CXX", sys.executable)  # any program that answers --version
    paths = dict(sysconfig.get_paths(), include=str(tmp_path))
    monkeypatch.setattr(toolchain.sysconfig, "get_paths", lambda: paths)
    reason = toolchain.compile_blocker("cpu")
    assert reason is not None and "Python.h" in reason and str(tmp_path) in reason


def test_probe_is_cached_and_warns_once(fresh_probe, monkeypatch, tmp_path):
    monkeypatch.setenv("CXX", str(tmp_path / "no-such-g++"))
    calls = []
    real = toolchain._works
    monkeypatch.setattr(toolchain, "_works", lambda c: calls.append(c) or real(c))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert [toolchain.compile_usable("cpu") for _ in range(5)] == [False] * 5
    assert len(calls) == 1, "the probe must run once per process, not per env"
    assert len([w for w in caught if "torch.compile cannot build" in str(w.message)]) == 1


def test_env_without_compiler_steps_eagerly(fresh_probe, monkeypatch, tmp_path):
    monkeypatch.setenv("CXX", str(tmp_path / "no-such-g++"))
    with pytest.warns(RuntimeWarning, match="cannot build here"):
        env = NavigationGame(GameConfig(env=EnvConfig(compile=True), num_envs=2))
    assert env._advance is env.dynamics
    env.rollout(3)


@pytest.mark.skipif(toolchain.compile_blocker("cpu") is not None, reason="needs g++ to show the contrast")
def test_env_with_compiler_compiles():
    env = NavigationGame(GameConfig(env=EnvConfig(compile=True), num_envs=2))
    assert env._advance is not env.dynamics


def test_training_without_compiler_trains_one_iteration(tmp_path):
    """The real CLI in a process where inductor's compiler (CXX) does not exist."""
    run_dir = tmp_path / "run"
    env = dict(os.environ, CXX=str(tmp_path / "no-such-g++"), WANDB_MODE="offline", OMP_NUM_THREADS="1")
    out = subprocess.run(
        [sys.executable, "-m", "navrl.cli.train", "iterations=1", "env.compile=true",
         "collector.envs_per_worker=6", "algo.horizon=16", "algo.minibatch_size=32", "eval_episodes=2",
         "env.max_steps=40", "logger=none", "threads=1", f"hydra.run.dir={run_dir}"],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr[-3000:]
    assert out.stderr.count("torch.compile cannot build here") == 1, out.stderr[-3000:]
    payload = load_checkpoint(run_dir / "checkpoints" / "last.pt")
    assert payload["iteration"] == 1
