"""Files from elsewhere are data: a crafted policy / checkpoint / TorchScript file is refused by
every loader and CLI, and nothing in it runs (issue 14)."""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
import torch

from navrl.deploy.runtime import load_runner
from navrl.training.checkpoint import FORMAT, CheckpointError, load_checkpoint, save_checkpoint
from navrl.training.loop import Trainer
from navrl.training.pretrained import load_policy
from tests.evaluation.conftest import save_tiny_policy
from tests.training.conftest import tiny_config


class _Payload:
    """Unpickling this object would create ``marker`` (what an attacker's file would do)."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (Path.touch, (self.marker,))


@pytest.fixture
def crafted(tmp_path):
    """A policy file that looks whole (format tag, real weights and config) with one hostile object."""
    genuine = save_tiny_policy(tmp_path / "genuine.pt")
    payload = torch.load(genuine, weights_only=True)
    marker = tmp_path / "pwned"
    payload["config"]["name"] = _Payload(marker)
    path = tmp_path / "crafted.pt"
    torch.save(payload, path)
    return path, marker


def test_the_crafted_file_would_run_code_if_unpickled(crafted):
    # The fixture is a real attack: the unsafe loader runs it (so the refusals below mean something).
    path, marker = crafted
    torch.load(path, weights_only=False)
    assert marker.exists()


@pytest.mark.parametrize("loader", [load_checkpoint, load_policy], ids=["load_checkpoint", "load_policy"])
def test_python_loaders_refuse_a_crafted_file(crafted, loader):
    path, marker = crafted
    with pytest.raises(CheckpointError, match="refused: it holds objects other than tensors"):
        loader(path)
    assert not marker.exists()


def test_training_resume_refuses_a_crafted_checkpoint(crafted, tmp_path):
    path, marker = crafted
    with pytest.raises(CheckpointError, match="refused"):
        Trainer(tiny_config(f"resume={path}"), tmp_path / "run")
    assert not marker.exists()


def test_genuine_files_still_load(tmp_path):
    payload = load_checkpoint(save_tiny_policy(tmp_path / "ok.pt"))
    assert payload["format"] == FORMAT and "navigator_actor" in payload["modules"]
    shipped = sorted((Path(__file__).parents[1] / "navrl" / "pretrained").glob("*.pt"))
    assert shipped, "no shipped policies found"
    for file in shipped:  # every shipped policy loads with weights_only=True
        actors, _ = load_policy(file)
        assert actors


def _cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, WANDB_MODE="offline")
    return subprocess.run(
        [sys.executable, *args], capture_output=True, text=True, env=env, cwd=cwd, timeout=240
    )


@pytest.mark.parametrize(
    "argv",
    [
        ["-m", "navrl.cli.eval", "controllers=[{policy}]", "scenarios=[chasing]", "episodes=2"],
        ["-m", "navrl.cli.export", "{policy}", "--out", "exported"],
        ["-m", "navrl.cli.train", "iterations=1", "env.compile=false", "logger=none", "resume={policy}"],
        [
            "-m",
            "navrl.cli.study",
            "robust",
            "controllers=[{policy}]",
            "scenarios=[chasing]",
            "episodes=2",
        ],
    ],
    ids=["navrl-eval", "navrl-export", "navrl-train", "navrl-study"],
)
def test_clis_refuse_a_crafted_file_in_one_line(crafted, tmp_path, argv):
    path, marker = crafted
    args = [a.format(policy=path) for a in argv]
    if "navrl.cli.export" not in args:
        args.append(f"hydra.run.dir={tmp_path / 'out'}")
    out = _cli(*args, cwd=tmp_path)
    assert out.returncode != 0
    assert "refused" in out.stderr and "Traceback" not in out.stderr, out.stderr[-2000:]
    assert not marker.exists()


def test_a_crafted_torchscript_file_is_refused(tmp_path):
    # The robot side (navrl.deploy: ROS node, ScanController) loads exported .ts.pt / .onnx files.
    genuine = tmp_path / "ok.ts.pt"
    torch.jit.script(torch.nn.Linear(2, 2)).save(str(genuine))
    marker = tmp_path / "pwned"
    hostile = pickle.dumps(_Payload(marker), protocol=2)
    crafted = tmp_path / "navigator.ts.pt"
    with zipfile.ZipFile(genuine) as src, zipfile.ZipFile(crafted, "w") as dst:
        for item in src.infolist():
            data = src.read(item.filename)
            dst.writestr(item, hostile if item.filename.endswith(("constants.pkl", "data.pkl")) else data)
    with pytest.raises(ValueError, match="not a TorchScript policy navrl can load"):
        load_runner(crafted)
    assert not marker.exists()


def test_non_finite_weights_are_never_written(tmp_path):
    path = save_tiny_policy(tmp_path / "good.pt")
    before = path.read_bytes()
    payload = torch.load(path, weights_only=True)
    name = next(iter(payload["modules"]["navigator_actor"]))
    payload["modules"]["navigator_actor"][name] = torch.full_like(
        payload["modules"]["navigator_actor"][name], float("nan")
    )
    with pytest.raises(CheckpointError, match="non-finite weights in navigator_actor"):
        save_checkpoint(path, payload)
    assert path.read_bytes() == before  # the good file stays
    assert not list(tmp_path.glob("*.tmp"))
