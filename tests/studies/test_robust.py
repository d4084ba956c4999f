"""The robustness suite (navrl-study robust): per-set configs, hand-computed scores, the CLI with
its cell cache, and bad keys that name themselves."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys

import pytest

from navrl.config import load
from navrl.config.schema import ConfigError
from navrl.config.study_schema import AdversarySet, StudyConfig, SuiteConfig, validate_study
from navrl.studies.robust import scores, set_config, unique_labels
from tests.evaluation.conftest import save_tiny_policy


def test_set_config_applies_speed_perception_and_crowd():
    study = StudyConfig(kind="robust", tau=0.3, n_adversaries=None)
    authors = AdversarySet(
        name="a", adversary_policy="navrl_discrete", max_speed=1.0, rho2={"blocking": 4.0, "*": 1.0}
    )
    blocking, chasing = set_config(study, authors, "blocking"), set_config(study, authors, "chasing")
    assert blocking.tau == 1.0 and blocking.adversary_policy == "navrl_discrete"
    assert blocking.env.aggressiveness.max_speed == [0.0, 1.0]
    assert blocking.env.aggressiveness.rho2 == [0.2, 4.0] and chasing.env.aggressiveness.rho2 == [0.2, 1.0]
    assert blocking.env.aggressiveness.side == [0.1, 0.4]  # unchanged
    crowd = set_config(study, AdversarySet(name="c", adversary_policy="still", n_adversaries=5), "crossing")
    assert crowd.n_adversaries == 5 and crowd.env.aggressiveness == study.env.aggressiveness


def _cell(controller, scenario, name, rate, n=100):
    return {"controller": controller, "scenario": scenario, "set": name, "success_rate": rate,
            "robot_episodes": n}  # fmt: skip


def test_scores_hand_computed():
    records = [
        _cell("x", "chasing", "s1", 0.8),
        _cell("x", "chasing", "s2", 0.4),
        _cell("x", "blocking", "s1", 0.5),
        _cell("x", "blocking", "s2", 0.1),
    ]
    rows = {r["scenario"]: r for r in scores(records)}
    chasing = rows["chasing"]
    assert chasing["mean_success"] == pytest.approx(0.6)
    # SE of the mean of two independent proportions: sqrt(.8*.2/100 + .4*.6/100) / 2.
    half = 1.959964 * math.sqrt(0.8 * 0.2 / 100 + 0.4 * 0.6 / 100) / 2
    assert chasing["mean_success_ci"] == pytest.approx([0.6 - half, 0.6 + half], abs=1e-5)
    assert chasing["worst_success"] == 0.4 and chasing["worst_set"] == "s2"
    low, high = chasing["worst_success_ci"]
    assert low < 0.4 < high
    overall = rows["all"]
    assert overall["cells"] == 4 and overall["mean_success"] == pytest.approx(0.45)
    assert overall["worst_success"] == 0.1 and overall["worst_set"] == "s2 (blocking)"


@pytest.mark.parametrize(
    ("suite", "key"),
    [
        (SuiteConfig(sets=[]), "suite.sets"),
        (SuiteConfig(sets=[AdversarySet(name="a"), AdversarySet(name="a")]), "suite.sets"),
        (SuiteConfig(sets=[AdversarySet(name="a")], only=["b"]), "suite.only"),
        (SuiteConfig(sets=[AdversarySet(name="a", kind="weird")]), r"suite.sets\[0\].kind"),
        (SuiteConfig(sets=[AdversarySet(name="a", max_speed=-1.0)]), r"suite.sets\[0\].max_speed"),
        (SuiteConfig(sets=[AdversarySet(name="a", rho2={"chasing": 0.0})]), r"suite.sets\[0\].rho2.chasing"),
    ],
)
def test_bad_suite_keys_name_the_key(suite, key):
    with pytest.raises(ConfigError, match=key):
        validate_study(StudyConfig(kind="robust", suite=suite))


def test_shipped_suite_composes():
    cfg = load("study.yaml", ["kind=robust"])
    names = [s["name"] for s in cfg.suite.sets]
    assert {"authors_test", "pursuit_1.0", "lead_1.5", "blocker_1.0", "standing_crowd"} <= set(names)
    assert {s["kind"] for s in cfg.suite.sets} == {"co-trained", "authors", "scripted", "crowd"}


def _study(run, cache, controllers):
    cmd = [
        sys.executable, "-m", "navrl.cli.study", "robust", f"controllers=[{','.join(controllers)}]",
        "scenarios=[chasing,blocking]", "episodes=6", "time_limit=6",
        "suite.only=[pursuit_1.0,blocker_1.5,standing_crowd]", f"suite.cache_dir={cache}",
        f"hydra.run.dir={run}",
    ]  # fmt: skip
    return subprocess.run(cmd, capture_output=True, text=True, env={**os.environ, "OMP_NUM_THREADS": "1"})


def test_cli_runs_the_suite_and_reuses_cached_cells(tmp_path):
    policy = save_tiny_policy(tmp_path / "tiny.pt")
    cache = tmp_path / "cells"
    proc = _study(tmp_path / "run1", cache, ["straight"])
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert len(list(cache.glob("*.json"))) == 3 * 2  # sets x scenarios
    proc = _study(tmp_path / "run2", cache, ["straight", str(policy)])
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert len(list(cache.glob("*.json"))) == 3 * 2 * 2  # only the new controller's cells ran
    data = json.loads((tmp_path / "run2" / "robust.json").read_text())
    cells = data["cells"]
    assert [(c["set"], c["scenario"], c["controller"]) for c in cells[:3]] == [
        ("pursuit_1.0", "chasing", "straight"), ("pursuit_1.0", "chasing", "tiny"),
        ("pursuit_1.0", "blocking", "straight"),
    ]  # fmt: skip
    first = json.loads((tmp_path / "run1" / "robust.json").read_text())["cells"]
    straight = [c for c in cells if c["controller"] == "straight"]
    assert [c["success_rate"] for c in straight] == [c["success_rate"] for c in first]
    assert {(s["controller"], s["scenario"]) for s in data["scores"]} == {
        (c, s) for c in ("straight", "tiny") for s in ("chasing", "blocking", "all")
    }
    md = (tmp_path / "run2" / "robust.md").read_text()
    assert "### chasing" in md and "| straight |" in md and "robust score" in md
    assert (tmp_path / "run2" / "figures" / "robust.png").stat().st_size > 1000
    assert (tmp_path / "run2" / "robust.csv").read_text().count("\n") == 1 + len(cells)


def test_cli_reports_a_bad_suite_key(tmp_path):
    cmd = [
        sys.executable,
        "-m",
        "navrl.cli.study",
        "robust",
        "suite.only=[nope]",
        f"hydra.run.dir={tmp_path}",
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ, "OMP_NUM_THREADS": "1"})
    assert proc.returncode == 2 and "suite.only" in proc.stderr and "Traceback" not in proc.stderr


def test_policy_files_with_one_stem_get_their_folder_in_the_label():
    labels = unique_labels(["runs/a/policy.pt", "runs/b/policy.pt", "x/navrl_y.pt", "cadrl"])
    assert labels == {
        "runs/a/policy.pt": "a/policy",
        "runs/b/policy.pt": "b/policy",
        "x/navrl_y.pt": "navrl_y",
        "cadrl": "cadrl",
    }


def test_cell_keys_ignore_result_neutral_switches_and_see_the_rest():
    import dataclasses

    from navrl.studies.robust import cell_key

    study = StudyConfig(kind="robust", controllers=["straight"], scenarios=["chasing"])

    def with_lidar(**changes):
        lidar = dataclasses.replace(study.env.lidar, **changes)
        return dataclasses.replace(study, env=dataclasses.replace(study.env, lidar=lidar))

    key = cell_key(with_lidar(cull=False), "chasing", "straight")
    assert cell_key(with_lidar(cull=True), "chasing", "straight") == key  # exact alternatives
    assert cell_key(with_lidar(n_beams=180), "chasing", "straight") != key
    # A process setting (navrl/runtime.py) changes speed, not readings: cached cells stay valid.
    untuned = dataclasses.replace(study, env=dataclasses.replace(study.env, tune_allocator=False))
    assert cell_key(untuned, "chasing", "straight") == cell_key(study, "chasing", "straight")
