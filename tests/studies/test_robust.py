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
from navrl.studies.robust import recipe_markdown, recipe_scores, scores, set_config, unique_labels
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


def _seeds(recipe_rates: dict[str, list[float]], episodes: int = 200) -> list[dict]:
    """Cells of controllers named after their recipe and seed: one set per rate, one scenario."""
    return [
        _cell(f"{name}{seed}", "chasing", f"s{i}", rate, episodes)
        for name, per_seed in recipe_rates.items()
        for seed, rates in enumerate(per_seed)
        for i, rate in enumerate(rates)
    ]


def test_recipe_scores_average_seeds_and_widen_with_their_spread():
    # Both recipes average 0.5 over seeds; "agree" has identical seeds, "split" seeds 0.3 and 0.7.
    records = _seeds({"agree": [[0.4, 0.6], [0.4, 0.6]], "split": [[0.2, 0.4], [0.6, 0.8]]}, 400)
    rows = recipe_scores(records, {"agree": ["agree0", "agree1"], "split": ["split0", "split1"]})
    at = {(r["recipe"], r["scenario"]): r for r in rows}
    agree, split = at["agree", "all"], at["split", "all"]
    assert agree["per_seed"] == pytest.approx([0.5, 0.5]) and split["per_seed"] == pytest.approx([0.3, 0.7])
    assert agree["mean_success"] == pytest.approx(0.5) and split["mean_success"] == pytest.approx(0.5)
    assert at["agree", "chasing"]["mean_success"] == pytest.approx(0.5)
    width = {k: r["mean_success_ci"][1] - r["mean_success_ci"][0] for k, r in (("a", agree), ("s", split))}
    # Seeds resampled: two seeds 0.4 apart leave means of 0.3 / 0.5 / 0.7 (a quarter each way).
    assert width["s"] > 0.3 > 0.06 > width["a"] > 0
    lo, hi = agree["mean_success_ci"]
    assert lo < 0.5 < hi
    assert "delta" not in agree and split["delta"] == pytest.approx(0.0)
    assert split["delta_ci"][0] < 0 < split["delta_ci"][1]
    md = recipe_markdown(rows)
    assert "| agree | 2 | 50.0% [" in md and "| split | 2 |" in md and "30.0 / 70.0" in md


def test_recipe_scores_see_a_real_difference():
    records = _seeds(
        {"low": [[0.30, 0.32], [0.31, 0.29], [0.30, 0.30]], "high": [[0.5, 0.52], [0.49, 0.51], [0.5, 0.5]]}
    )
    rows = recipe_scores(records, {"low": ["low0", "low1", "low2"], "high": ["high0", "high1", "high2"]})
    high = next(r for r in rows if r["recipe"] == "high" and r["scenario"] == "all")
    assert high["delta"] == pytest.approx(0.2, abs=1e-9)
    assert 0.1 < high["delta_ci"][0] < 0.2 < high["delta_ci"][1] < 0.3


def test_recipe_seeds_must_share_their_cells():
    records = _seeds({"r": [[0.4, 0.6], [0.5]]})
    with pytest.raises(ConfigError, match=r"suite.recipes.r: its seeds have different cells"):
        recipe_scores(records, {"r": ["r0", "r1"]})


def test_recipes_must_name_two_listed_controllers():
    suite = SuiteConfig(sets=[AdversarySet(name="a")], recipes={"r": ["x", "y"]})
    validate_study(StudyConfig(kind="robust", controllers=["x", "y"], suite=suite))
    for controllers, members in ((["x", "y"], ["x"]), (["x"], ["x", "y"]), (["x", "y"], ["x", "x"])):
        bad = SuiteConfig(sets=[AdversarySet(name="a")], recipes={"r": members})
        with pytest.raises(ConfigError, match=r"suite.recipes.r="):
            validate_study(StudyConfig(kind="robust", controllers=controllers, suite=bad))


@pytest.mark.parametrize(
    ("suite", "key"),
    [
        (SuiteConfig(sets=[]), "suite.sets"),
        (SuiteConfig(sets=[AdversarySet(name="a"), AdversarySet(name="a")]), "suite.sets"),
        (SuiteConfig(sets=[AdversarySet(name="a")], only=["b"]), "suite.only"),
        (SuiteConfig(sets=[AdversarySet(name="a", kind="weird")]), r"suite.sets\[0\].kind"),
        (SuiteConfig(sets=[AdversarySet(name="a", max_speed=-1.0)]), r"suite.sets\[0\].max_speed"),
        (SuiteConfig(sets=[AdversarySet(name="a", rho2={"chasing": 0.0})]), r"suite.sets\[0\].rho2.chasing"),
        (SuiteConfig(sets=[AdversarySet(name="a")], rename={"orca": " "}), r"suite.rename.orca"),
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


def _study(run, cache, controllers, *extra):
    cmd = [
        sys.executable, "-m", "navrl.cli.study", "robust", f"controllers=[{','.join(controllers)}]",
        "scenarios=[chasing,blocking]", "episodes=6", "time_limit=6",
        "suite.only=[pursuit_1.0,blocker_1.5,standing_crowd]", f"suite.cache_dir={cache}",
        f"hydra.run.dir={run}", *extra,
    ]  # fmt: skip
    return subprocess.run(cmd, capture_output=True, text=True, env={**os.environ, "OMP_NUM_THREADS": "1"})


def test_cli_runs_the_suite_and_reuses_cached_cells(tmp_path):
    policy = save_tiny_policy(tmp_path / "tiny.pt")
    cache = tmp_path / "cells"
    proc = _study(tmp_path / "run1", cache, ["straight"])
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert len(list(cache.glob("*.json"))) == 3 * 2  # sets x scenarios
    # The two as seeds of one recipe: a recipe row beside the per-controller scores.
    proc = _study(
        tmp_path / "run2", cache, ["straight", str(policy)], f"+suite.recipes.both=[straight,{policy}]"
    )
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
    both = {r["scenario"]: r for r in data["recipes"]}
    mean = {s["scenario"]: s["mean_success"] for s in data["scores"] if s["controller"] == "straight"}
    tiny = {s["scenario"]: s["mean_success"] for s in data["scores"] if s["controller"] == "tiny"}
    assert both["all"]["per_seed"] == pytest.approx([mean["all"], tiny["all"]])
    assert "### recipes" in md and "| both | 2 |" in md
    # The same scores from the saved file, no episode run (an empty cache would otherwise fill).
    saved = tmp_path / "run2" / "robust.json"
    extra = (f"suite.from_results=[{saved}]", "+suite.recipes.both=[straight,tiny]")
    proc = _study(tmp_path / "run3", tmp_path / "empty", ["tiny", "straight"], *extra)
    assert proc.returncode == 0, proc.stderr[-3000:]
    again = json.loads((tmp_path / "run3" / "robust.json").read_text())
    assert not (tmp_path / "empty").exists()
    assert {c["controller"] for c in again["cells"][:3]} == {"tiny"}  # in `controllers` order
    assert sorted(again["scores"], key=str) == sorted(data["scores"], key=str)
    assert again["recipes"] == data["recipes"]
    proc = _study(tmp_path / "run4", cache, ["nobody"], f"suite.from_results=[{saved}]")
    assert proc.returncode == 2 and "suite.from_results: no cells for ['nobody']" in proc.stderr
    # Renamed, the rows (and the recipe's seeds) carry the new name; the numbers stay.
    proc = _study(
        tmp_path / "run5", tmp_path / "empty", ["tiny", "straight"], *extra, "+suite.rename.tiny=shipped"
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    renamed = json.loads((tmp_path / "run5" / "robust.json").read_text())
    assert {s["controller"] for s in renamed["scores"]} == {"shipped", "straight"}
    assert [s["mean_success"] for s in renamed["scores"]] == [s["mean_success"] for s in again["scores"]]
    assert [r["per_seed"] for r in renamed["recipes"]] == [r["per_seed"] for r in data["recipes"]]
    assert renamed["recipes"][0]["seeds"] == ["straight", "shipped"]
    assert "| shipped |" in (tmp_path / "run5" / "robust.md").read_text()
    proc = _study(
        tmp_path / "run6",
        tmp_path / "empty",
        ["tiny"],
        f"suite.from_results=[{saved}]",
        "+suite.rename.tinny=x",
    )
    assert proc.returncode == 2 and "suite.rename: ['tinny'] name no controller's label" in proc.stderr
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


def test_held_out_constants_key_only_the_cells_their_strategies_drive():
    import dataclasses

    from navrl.studies.robust import cell_key

    study = StudyConfig(kind="robust", controllers=["straight"], scenarios=["chasing"])

    def keyed(driver, **opponents):
        env = dataclasses.replace(study.env, opponents=dataclasses.replace(study.env.opponents, **opponents))
        return cell_key(dataclasses.replace(study, env=env, adversary_policy=driver), "chasing", "straight")

    # A pursuit cell cached before the held-out strategies existed keeps its key ...
    assert keyed("pursuit", zigzag_angle=0.3, ambush_radius=1.0) == keyed("pursuit")
    # ... while a zigzag or ambush cell sees its own constants, and training draws see theirs.
    assert keyed("zigzag", zigzag_angle=0.3) != keyed("zigzag")
    assert keyed("ambush", ambush_radius=1.0) != keyed("ambush")
    assert keyed("ambush", zigzag_angle=0.3) == keyed("ambush")
    drawn = {"scripted_fraction": 0.5, "strategies": ["zigzag"]}
    assert keyed("pursuit", zigzag_angle=0.3, **drawn) != keyed("pursuit", **drawn)


def test_the_held_out_suite_composes_and_stays_held_out():
    """`suite=heldout` selects strategies that no shipped recipe (conf/experiment/) trains against."""
    from pathlib import Path

    import yaml

    from navrl.config.schema import HELD_OUT_STRATEGIES

    study = load("study.yaml", ["kind=robust", "suite=heldout"])
    assert [s.kind for s in study.suite.sets] == ["held-out"] * 10
    assert {s.adversary_policy for s in study.suite.sets} == set(HELD_OUT_STRATEGIES)
    assert study.suite.cache_dir is None and study.suite.only == []  # study.yaml's keys still apply
    conf = Path(__file__).resolve().parents[2] / "conf"
    recipes = [*sorted((conf / "experiment").glob("*.yaml")), *sorted((conf / "ablation").glob("*.yaml"))]
    for path in [conf / "env" / "default.yaml", *recipes]:
        text = yaml.safe_load(path.read_text()) or {}
        strategies = (text.get("env", text).get("opponents") or {}).get("strategies", [])
        assert not set(strategies) & set(HELD_OUT_STRATEGIES), path


def test_the_suite_pins_its_learned_adversaries():
    """Re-shipping navrl_discrete & co. must not change the suite: every learned adversary set names
    an adversaries-only copy under navrl/pretrained/suite/ (scripted drivers need no file)."""
    from navrl.config.eval_schema import SCRIPTED_ADVERSARIES
    from navrl.training.pretrained import PRETRAINED_DIR, load_policy, pretrained_path

    study = load("study.yaml", ["kind=robust"])
    learned = [s for s in study.suite.sets if s.adversary_policy not in SCRIPTED_ADVERSARIES]
    assert {s.kind for s in learned} == {"co-trained", "authors"}
    for adversaries in learned:
        path = pretrained_path(adversaries.adversary_policy)
        assert path is not None and path.parent == PRETRAINED_DIR / "suite", adversaries
        actors, _ = load_policy(adversaries.adversary_policy)
        assert set(actors) == {"adversary_actor"}


def test_adversaries_only_copy_keeps_the_weights_and_drops_the_navigator(tmp_path):
    import torch

    from navrl.evaluation.controllers import check_adversary, check_controller
    from navrl.training.pretrained import load_policy, pretrained_path, write_adversaries_only

    full = save_tiny_policy(tmp_path / "full.pt")
    copy = write_adversaries_only(full, tmp_path / "suite" / "adv.pt")
    assert copy.stat().st_size < full.stat().st_size
    (original, _), (kept, _) = load_policy(full), load_policy(copy)
    assert set(kept) == {"adversary_actor"}
    expected = original["adversary_actor"].state_dict()
    assert all(torch.equal(v, expected[k]) for k, v in kept["adversary_actor"].state_dict().items())
    check_adversary(str(copy))
    with pytest.raises(ConfigError, match="no navigator actor"):
        check_controller(str(copy))
    # Names resolve inside navrl/pretrained only.
    assert pretrained_path("suite/cotrained_discrete") is not None
    assert pretrained_path("../pretrained/navrl_discrete") is None and pretrained_path("/etc/passwd") is None
    assert pretrained_path("suite/no_such_set") is None
    with pytest.raises(ConfigError, match="is not shipped"):
        check_adversary("suite/no_such_set")


def test_saved_cells_join_a_suite_run_in_parts_and_keep_the_first_copy_of_a_cell(tmp_path):
    from navrl.studies.robust import saved_cells

    def cell(label, set_name, scenario, rate):
        return {"controller": label, "set": set_name, "scenario": scenario, "success_rate": rate}

    first = tmp_path / "first.json"
    first.write_text(
        json.dumps({"cells": [cell("a", "lead_1.0", "chasing", 0.5), cell("b", "lead_1.0", "chasing", 0.1)]})
    )
    second = tmp_path / "second.json"
    second.write_text(
        json.dumps({"cells": [cell("a", "lead_1.0", "chasing", 0.9), cell("a", "still", "crossing", 0.7)]})
    )
    joined = saved_cells([str(first), str(second)], ["a"])
    assert [(c["set"], c["scenario"], c["success_rate"]) for c in joined] == [
        ("lead_1.0", "chasing", 0.5),  # the first file's copy of a cell both hold
        ("still", "crossing", 0.7),  # the part only the second file holds
    ]
    assert [c["controller"] for c in saved_cells([str(first), str(second)], ["b", "a"])] == ["b", "a", "a"]
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"cells": [1, 2]}))
    with pytest.raises(ConfigError, match=r"is not a robust\.json"):
        saved_cells([str(bad)], ["a"])
