"""init_from: a run starts from another policy's actors (fine-tuning), everything else fresh."""

from __future__ import annotations

import pytest
import torch

from navrl.config.schema import ConfigError
from navrl.training import Trainer
from navrl.training.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from tests.training.conftest import tiny_config


def _perturbed_policy(tmp_path):
    """A policy file whose actors differ from any fresh run's (same seed, same config)."""
    trainer = Trainer(tiny_config("iterations=1"), tmp_path / "source")
    with torch.no_grad():
        for name in ("navigator_actor", "adversary_actor"):
            for p in trainer.modules[name].parameters():
                p.add_(0.5)
    return trainer, trainer.export_policy(tmp_path / "source.pt")


def test_init_from_loads_both_actors_and_leaves_critics_and_counters_fresh(tmp_path):
    source, path = _perturbed_policy(tmp_path)
    fresh = Trainer(tiny_config("iterations=1"), tmp_path / "fresh")
    run = Trainer(tiny_config("iterations=1", f"init_from={path}"), tmp_path / "run")
    assert sorted(run.initialised_from) == ["adversary_actor", "navigator_actor"]
    for name in ("navigator_actor", "adversary_actor"):
        for a, b in zip(run.modules[name].state_dict().values(), source.modules[name].state_dict().values()):
            assert torch.equal(a, b), name
    for name in ("navigator_critic", "adversary_critic"):
        for a, b in zip(run.modules[name].state_dict().values(), fresh.modules[name].state_dict().values()):
            assert torch.equal(a, b), name
    assert (run.iteration, run.frames) == (0, 0)
    # The pool's snapshots start as copies of the initialised adversary, not of a fresh one.
    pooled = Trainer(
        tiny_config("iterations=1", f"init_from={path}", "env.opponents.pool_fraction=0.5"), tmp_path / "pool"
    )
    slot = pooled.modules["adversary_pool"].state_dict()
    actor = pooled.modules["adversary_actor"].state_dict()
    for key, value in actor.items():
        matches = [v for k, v in slot.items() if k.endswith(key)]
        assert matches and all(torch.equal(m, value) for m in matches), key


def test_init_from_a_navigator_only_file_keeps_the_fresh_adversary(tmp_path):
    _, path = _perturbed_policy(tmp_path)
    payload = load_checkpoint(path)
    payload["modules"].pop("adversary_actor")
    save_checkpoint(tmp_path / "nav_only.pt", payload)
    fresh = Trainer(tiny_config("iterations=1"), tmp_path / "fresh")
    run = Trainer(tiny_config("iterations=1", f"init_from={tmp_path / 'nav_only.pt'}"), tmp_path / "run")
    assert run.initialised_from == ["navigator_actor"]
    ours, theirs = run.modules["adversary_actor"], fresh.modules["adversary_actor"]
    for a, b in zip(ours.parameters(), theirs.parameters()):
        assert torch.equal(a, b)


def test_init_actors_adversary_starts_a_fresh_wider_navigator_against_the_files_adversaries(tmp_path):
    source, path = _perturbed_policy(tmp_path)
    # The navigator's width no longer matches the file's: only the adversary is loaded.
    wide = ("model.lidar_fc=64", "model.hidden=48")
    fresh = Trainer(tiny_config("iterations=1", *wide), tmp_path / "fresh")
    run = Trainer(
        tiny_config("iterations=1", *wide, f"init_from={path}", "init_actors=[adversary]"), tmp_path / "run"
    )
    assert run.initialised_from == ["adversary_actor"]
    for a, b in zip(
        run.modules["adversary_actor"].parameters(), source.modules["adversary_actor"].parameters()
    ):
        assert torch.equal(a, b)
    for a, b in zip(
        run.modules["navigator_actor"].parameters(), fresh.modules["navigator_actor"].parameters()
    ):
        assert torch.equal(a, b)
    # Without init_actors the wider navigator does not fit the file's.
    with pytest.raises(CheckpointError):
        Trainer(tiny_config("iterations=1", *wide, f"init_from={path}"), tmp_path / "both")


@pytest.mark.parametrize("value", ["[]", "[navigator,navigator]", "[critic]"])
def test_bad_init_actors_name_their_key(value):
    with pytest.raises(ConfigError, match="init_actors"):
        tiny_config(f"init_actors={value}")


def test_init_from_refuses_missing_mismatched_and_empty_sources(tmp_path):
    _, path = _perturbed_policy(tmp_path)
    with pytest.raises(CheckpointError, match="does not exist"):
        Trainer(tiny_config(f"init_from={tmp_path / 'nope.pt'}"), tmp_path / "a")
    with pytest.raises(CheckpointError, match="no shipped policy 'navrl_robust_lon'; available"):
        Trainer(tiny_config("init_from=navrl_robust_lon"), tmp_path / "a2")
    with pytest.raises(CheckpointError, match="does not match this config for 'navigator_actor'"):
        Trainer(tiny_config("model.hidden=64", f"init_from={path}"), tmp_path / "b")
    payload = load_checkpoint(path)
    save_checkpoint(tmp_path / "empty.pt", {**payload, "modules": {}})
    with pytest.raises(CheckpointError, match="holds none of this run's actors"):
        Trainer(tiny_config(f"init_from={tmp_path / 'empty.pt'}"), tmp_path / "c")
    with pytest.raises(ConfigError, match="init_from"):
        tiny_config("init_from=' '")


def test_resume_wins_over_init_from(tmp_path):
    _, path = _perturbed_policy(tmp_path)
    first = Trainer(tiny_config("iterations=1"), tmp_path / "first")
    first.run()
    ckpt = tmp_path / "first" / "checkpoints" / "last.pt"
    resumed = Trainer(tiny_config("iterations=2", f"resume={ckpt}", f"init_from={path}"), tmp_path / "r")
    assert resumed.initialised_from == []
    ours, theirs = resumed.modules["navigator_actor"], first.modules["navigator_actor"]
    for a, b in zip(ours.parameters(), theirs.parameters()):
        assert torch.equal(a, b)
