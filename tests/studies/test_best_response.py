"""Best-response adversaries: the frozen controller never changes, only fresh adversaries learn;
the study runs through the CLI; bad keys name themselves."""

from __future__ import annotations

import copy
import dataclasses
import json
import os
import subprocess
import sys

import pytest
import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictModule

from navrl.baselines import make_controller
from navrl.config import load, to_train_config
from navrl.config.schema import ConfigError
from navrl.config.study_schema import BestResponseConfig, StudyConfig, validate_study
from navrl.evaluation.controllers import WithExploration, check_adversary
from navrl.evaluation.runner import CellResult
from navrl.game import NavigationGame
from navrl.game.outcomes import EpisodeRecords
from navrl.models.builders import make_navigator_actor
from navrl.studies.best_response import pooled
from navrl.training.frozen import FrozenNavigator
from navrl.training.loop import Trainer
from navrl.training.pretrained import load_policy
from tests.evaluation.conftest import TINY_MODEL, save_tiny_policy

TINY_RUN = [
    "env.compile=false",
    "logger=none",
    "scenario=mixed",
    "scenario.tau=1.0",
    "schedule=constant",
    "algo=ppo_tuned",
    "collector.envs_per_worker=6",
    "algo.horizon=16",
    "algo.minibatch_size=32",
    "iterations=3",
    "eval_episodes=0",
    *TINY_MODEL,
]


def _state(module: torch.nn.Module) -> dict[str, torch.Tensor]:
    return {k: v.detach().clone() for k, v in module.state_dict().items()}


def test_frozen_navigator_is_never_updated_while_fresh_adversaries_learn(tmp_path):
    cfg = to_train_config(load("train.yaml", TINY_RUN))
    probe = NavigationGame(dataclasses.replace(cfg.game(), num_envs=1))
    torch.manual_seed(123)
    actor = make_navigator_actor(probe.full_observation_spec, probe.full_action_spec, cfg.model)
    navigator = WithExploration(actor, deterministic=True)
    before = _state(actor)
    trainer = Trainer(cfg, tmp_path, frozen_navigator=navigator)
    adversary_before = _state(trainer.modules["adversary_actor"])
    # Nothing of the navigator is trained: no module, no loss, no optimiser holds its parameters.
    assert set(trainer.modules) == {"adversary_actor", "adversary_critic"}
    assert set(trainer.learner.learners) == {"adversary"}
    assert trainer.learner.trained_groups == ["adversary"]
    optimised = {
        id(p) for g in trainer.learner.learners["adversary"].optimizer.param_groups for p in g["params"]
    }
    assert not optimised & {id(p) for p in actor.parameters()}
    summary = trainer.run()
    assert summary["iterations"] == 3 and summary["frozen_navigator"]
    after = _state(actor)
    assert all(torch.equal(before[k], after[k]) for k in before)  # bit-identical
    moved = [
        k
        for k, v in _state(trainer.modules["adversary_actor"]).items()
        if not torch.equal(v, adversary_before[k])
    ]
    assert moved  # the adversaries did learn
    # The saved adversaries are the trained ones, loadable on their own (no navigator in the file).
    actors, _ = load_policy(tmp_path / "policy.pt")
    assert set(actors) == {"adversary_actor"}
    saved = actors["adversary_actor"].state_dict()
    assert all(torch.equal(saved[k], v) for k, v in trainer.modules["adversary_actor"].state_dict().items())


def test_adversaries_start_from_the_seed_whatever_the_controller(tmp_path):
    cfg = to_train_config(load("train.yaml", [*TINY_RUN, "seed=7"]))
    first = Trainer(cfg, tmp_path / "a", frozen_navigator=make_controller("straight", cfg.game()))
    probe = NavigationGame(dataclasses.replace(cfg.game(), num_envs=1))
    actor = make_navigator_actor(probe.full_observation_spec, probe.full_action_spec, cfg.model)
    second = Trainer(cfg, tmp_path / "b", frozen_navigator=actor)
    a, b = _state(first.modules["adversary_actor"]), _state(second.modules["adversary_actor"])
    assert all(torch.equal(a[k], b[k]) for k in a)


def test_a_frozen_navigator_needs_adversaries_to_train(tmp_path):
    cfg = to_train_config(load("train.yaml", [*TINY_RUN, "scenario=swap6"]))
    with pytest.raises(ValueError, match="adversar"):
        Trainer(cfg, tmp_path, frozen_navigator=make_controller("straight", cfg.game()))


def test_pooled_seeds_keep_rows_apart():
    def cell(outcomes):
        n = len(outcomes)
        rec = EpisodeRecords(
            *(torch.zeros(n).numpy() for _ in range(5)),
            row=torch.arange(n).numpy(),
            agent=0 * torch.arange(n).numpy(),
        )
        rec.outcome = torch.tensor(outcomes).numpy()
        return CellResult("chasing", "straight", n, rec, None, 10, 1.0)

    out = pooled([cell([0, 1]), cell([0, 0, 2])])
    assert out.episodes == 5 and out.wall_s == 2.0
    assert out.records.row.tolist() == [0, 1, 2, 3, 4]
    assert out.records.outcome.tolist() == [0, 1, 0, 0, 2]


@pytest.mark.parametrize(
    ("change", "key"),
    [
        ({"frames": 0}, "best_response.frames"),
        ({"seeds": []}, "best_response.seeds"),
        ({"seeds": [1, 1]}, "best_response.seeds"),
        ({"train_overrides": ["schedule=linear"]}, "best_response.train_overrides"),
        ({"train_overrides": ["seed=3"]}, "best_response.train_overrides"),
        ({"train_overrides": ["algo=nonexistent"]}, "best_response.train_overrides"),
        ({"train_overrides": ["algo.lr=-1"]}, r"best_response.train_overrides.*algo\.lr"),
    ],
)
def test_bad_best_response_keys_name_the_key(change, key):
    study = StudyConfig(kind="best_response", best_response=BestResponseConfig(**change))
    with pytest.raises(ConfigError, match=key):
        validate_study(study)


def test_best_response_refuses_an_evaluation_only_planner():
    study = StudyConfig(kind="best_response", controllers=["orca", "clairvoyant"])
    with pytest.raises(ConfigError, match=r"controllers=\['clairvoyant'\]"):
        validate_study(study)


def test_cli_runs_a_tiny_study(tmp_path):
    policy = save_tiny_policy(tmp_path / "tiny.pt")
    run = tmp_path / "run"
    overrides = ["algo=ppo_tuned", "env.compile=false", "collector.envs_per_worker=8", "algo.horizon=32",
                 "algo.minibatch_size=128", *TINY_MODEL]  # fmt: skip
    cmd = [
        sys.executable, "-m", "navrl.cli.study", "best_response", f"controllers=[straight,{policy}]",
        f"adversary_policy={policy}", "scenarios=[chasing,crossing]", "episodes=6", "time_limit=8",
        "best_response.frames=1000", "best_response.seeds=[0,1]",
        "best_response.train_overrides=[" + ",".join(f"'{o}'" for o in overrides) + "]",
        f"hydra.run.dir={run}",
    ]  # fmt: skip
    proc = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ, "OMP_NUM_THREADS": "1"})
    assert proc.returncode == 0, proc.stderr[-3000:]
    data = json.loads((run / "best_response.json").read_text())
    assert data["meta"]["frames_per_run"] == 1024  # 1000 frames rounded up to 4 iterations of 8 x 32
    rows = [(r["controller"], r["paradigm"]) for r in data["rows"]]
    assert rows == [
        ("straight", "chasing"),
        ("straight", "crossing"),
        ("tiny", "chasing"),
        ("tiny", "crossing"),
    ]
    for r in data["rows"]:
        assert r["standard_episodes"] == 6 and r["best_response_episodes"] == 12  # 2 seeds pooled
        assert r["drop"] == pytest.approx(r["standard_success"] - r["best_response_success"])
    assert [(t["controller"], t["seed"], t["frames"]) for t in data["training"]] == [
        ("straight", 0, 1024), ("straight", 1, 1024), ("tiny", 0, 1024), ("tiny", 1, 1024),
    ]  # fmt: skip
    # Same seed, same fresh adversaries, different opponents: the trained weights differ by controller.
    a, b = (
        load_policy(run / "adversaries" / c / "seed0" / "policy.pt")[0]["adversary_actor"]
        for c in ("straight", "tiny")
    )
    assert any(not torch.equal(x, y) for x, y in zip(a.state_dict().values(), b.state_dict().values()))
    check_adversary(
        str(run / "adversaries" / "tiny" / "seed1" / "policy.pt")
    )  # re-evaluable as adversary_policy
    table = (run / "best_response.md").read_text()
    assert table.startswith(
        "| controller | paradigm | standard success (tiny) | best-response success | drop |"
    )
    assert len(table.strip().splitlines()) == 2 + 4
    assert (run / "best_response.csv").read_text().count("\n") == 5
    assert (run / "figures" / "best_response.png").stat().st_size > 1000


def test_cli_reports_a_bad_key(tmp_path):
    cmd = [
        sys.executable,
        "-m",
        "navrl.cli.study",
        "best_response",
        "best_response.frames=0",
        f"hydra.run.dir={tmp_path}",
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ, "OMP_NUM_THREADS": "1"})
    assert proc.returncode == 2 and "best_response.frames" in proc.stderr


def test_frozen_wrapper_keeps_eval_mode_and_records_no_graph():
    net = torch.nn.Sequential(torch.nn.Linear(2, 2), torch.nn.Dropout(0.5))
    key = ("navigator", "observation", "velocity")
    module = TensorDictModule(net, in_keys=[key], out_keys=[("navigator", "action")])
    frozen = FrozenNavigator(copy.deepcopy(module)).train()
    assert not frozen.module.training
    td = TensorDict({key: torch.ones(4, 1, 2)}, [4])
    out = frozen(td)["navigator", "action"]
    assert not out.requires_grad
    assert torch.equal(out, frozen(td.clone())["navigator", "action"])  # no dropout: deterministic
    with pytest.raises(ValueError, match="navigator"):
        FrozenNavigator(TensorDictModule(net, in_keys=["x"], out_keys=["y"]))
