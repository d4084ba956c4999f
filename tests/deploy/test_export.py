"""navrl-export: TorchScript and ONNX files reproduce the TensorDict actor's deterministic action."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch
from tensordict import TensorDict
from torchrl.envs.utils import ExplorationType, set_exploration_type

from navrl.cli.export import main as export_main
from navrl.deploy.export import example_inputs
from navrl.deploy.policy import DeterministicNavigator, PolicyMeta
from navrl.deploy.runtime import load_runner
from navrl.models.precision import fp32_copy
from navrl.training.loop import Trainer
from tests.training.conftest import tiny_config

pytest.importorskip("onnxruntime")


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A run folder with the two files a Trainer writes: policy.pt and checkpoints/last.pt."""
    path = tmp_path_factory.mktemp("run")
    trainer = Trainer(tiny_config("name=export_test"), path)
    with torch.no_grad():  # move the weights off their init so a wrong load would show
        for p in trainer.modules["navigator_actor"].parameters():
            p.add_(0.05 * torch.randn_like(p))
    trainer.export_policy(path / "policy.pt")
    trainer.save(path / "checkpoints" / "last.pt")
    return path, trainer


def _td(inputs):
    lidar, goal, velocity = inputs
    obs = {"lidar": lidar, "goal_polar": goal, "velocity": velocity}
    return TensorDict({"navigator": {"observation": obs}}, batch_size=[lidar.shape[0]])


def _exported(out):
    meta = PolicyMeta.from_json(out / "navigator.json")
    return meta, load_runner(out / "navigator.ts.pt"), load_runner(out / "navigator.onnx")


@pytest.mark.parametrize("checkpoint", ["policy.pt", "checkpoints/last.pt"])
def test_exported_files_match_the_actor(run_dir, tmp_path, checkpoint, capsys):
    path, trainer = run_dir
    export_main([str(path / checkpoint), "--out", str(tmp_path)])
    assert "onnx_vs_torchscript" in capsys.readouterr().out
    meta, ts, onnx_runner = _exported(tmp_path)
    # The files compute in fp32 whatever the run trained in (model.precision=auto: bf16 on a CPU
    # that has it), so they match the actor in fp32.
    actor = fp32_copy(trainer.modules["navigator_actor"])
    for batch in (1, 7):  # the files were traced at batch 2: the batch dim must stay dynamic
        inputs = example_inputs(meta, batch, torch.Generator().manual_seed(batch))
        with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
            expected = actor(_td(inputs))["navigator", "action"]
            eager = DeterministicNavigator.from_actor(actor)(*inputs)
            scripted = ts(*inputs)
        onnx = onnx_runner(*inputs)
        assert expected.shape == (batch, 2)
        torch.testing.assert_close(eager, expected, atol=1e-6, rtol=0)
        torch.testing.assert_close(scripted, expected, atol=1e-5, rtol=0)
        assert isinstance(onnx, torch.Tensor)
        np.testing.assert_allclose(onnx.numpy(), expected.numpy(), atol=1e-5, rtol=0)
        assert (expected[:, 0] >= 0).all() and (expected.abs() <= 1).all()


def test_a_bf16_trained_actor_exports_in_fp32(tmp_path):
    """An actor that autocasts its LIDAR trunk to bf16 (model.precision=bf16, or auto on a bf16
    CPU) exports an fp32 graph that onnxruntime loads and that matches the actor run in fp32; the
    actor itself keeps its precision."""
    trainer = Trainer(tiny_config("name=export_bf16", "model.precision=bf16"), tmp_path / "run")
    trainer.export_policy(tmp_path / "policy.pt")
    export_main([str(tmp_path / "policy.pt"), "--out", str(tmp_path / "out")])
    meta, ts, onnx_runner = _exported(tmp_path / "out")
    actor = trainer.modules["navigator_actor"]
    inputs = example_inputs(meta, 3, torch.Generator().manual_seed(3))
    with torch.no_grad():
        fp32 = DeterministicNavigator.from_actor(fp32_copy(actor))(*inputs)
        bf16 = DeterministicNavigator.from_actor(actor)(*inputs)
        scripted = ts(*inputs)
    np.testing.assert_allclose(onnx_runner(*inputs).numpy(), fp32.numpy(), atol=1e-5, rtol=0)
    torch.testing.assert_close(scripted, fp32, atol=1e-5, rtol=0)
    assert not torch.equal(bf16, fp32), "the actor still autocasts: fp32_copy left it as it was"


def test_deterministic_action_is_the_squashed_mean(run_dir):
    _, trainer = run_dir
    actor = trainer.modules["navigator_actor"]
    meta = PolicyMeta(360, 3, 3.5, (0.0, -1.0), (1.0, 1.0), 0.1)
    inputs = example_inputs(meta, 4, torch.Generator().manual_seed(0))
    with torch.no_grad():
        loc, _ = actor[0].module(*inputs)
        action = DeterministicNavigator.from_actor(actor)(*inputs)
    # v in [0, 1]: (tanh + 1) / 2; omega in [-1, 1]: tanh.
    torch.testing.assert_close(action[:, 0], (torch.tanh(loc[:, 0]) + 1) / 2)
    torch.testing.assert_close(action[:, 1], torch.tanh(loc[:, 1]))


def test_metadata_describes_the_training_env(run_dir, tmp_path):
    path, trainer = run_dir
    export_main([str(path / "policy.pt"), "--out", str(tmp_path), "--stem", "nav"])
    data = json.loads((tmp_path / "nav.json").read_text())
    env = trainer.cfg.env
    assert (data["n_beams"], data["n_frames"], data["max_range"]) == (360, 3, 3.5)
    assert data["action_low"] == [env.limits.navigator_v_min, -env.limits.navigator_omega_max]
    assert data["action_high"] == [env.limits.navigator_v_max, env.limits.navigator_omega_max]
    assert data["dt"] == env.dt and data["config_name"] == "export_test"
    assert data["inputs"]["lidar"] == ["B", 3, 360]


def test_missing_checkpoint_is_a_clear_error(tmp_path):
    with pytest.raises(SystemExit, match="does not exist"):
        export_main([str(tmp_path / "nope.pt"), "--out", str(tmp_path)])
