"""The ablation study: aggregation over seeds against hand-computed values, and a tiny real sweep
(navrl-train -m with two rows) read and evaluated by `navrl-study ablation` through the CLI."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from navrl.studies.ablation import ALL, AblationRun, aggregate, bootstrap_seed_means, config_difference
from tests.training.conftest import TINY


def run(row: str, seed: int, counts: dict[str, tuple[int, int]], config=None) -> AblationRun:
    return AblationRun(row, seed, Path(f"/x/{row}/{seed}"), config or {"seed": seed}, counts=counts)


def test_row_success_is_the_mean_over_seeds_and_delta_is_against_the_reference():
    runs = [
        run("reference", 0, {"chasing": (50, 100), "blocking": (30, 100)}),
        run("reference", 1, {"chasing": (70, 100), "blocking": (10, 100)}),
        run("linear", 0, {"chasing": (10, 50), "blocking": (0, 50)}, {"schedule": {"name": "linear"}}),
        run("linear", 1, {"chasing": (20, 50), "blocking": (5, 50)}, {"schedule": {"name": "linear"}}),
    ]
    records = aggregate(runs, ["chasing", "blocking"], "reference", samples=4000, seed=1)
    ref, lin = records
    assert [r["row"] for r in records] == ["reference", "linear"]
    assert ref["chasing/success_rate"] == pytest.approx(0.6)  # (0.5 + 0.7) / 2
    assert ref["blocking/success_rate"] == pytest.approx(0.2)
    assert ref[f"{ALL}/per_seed"] == pytest.approx([0.4, 0.4])  # pooled per seed: 80/200 each
    assert lin[f"{ALL}/per_seed"] == pytest.approx([0.1, 0.25])
    assert lin[f"{ALL}/success_rate"] == pytest.approx(0.175)
    assert lin[f"{ALL}/delta"] == pytest.approx(0.175 - 0.4)
    lo, hi = lin[f"{ALL}/delta_ci"]
    assert lo < -0.225 < hi and hi < 0  # a clear drop: the CI excludes 0
    for r in records:
        for column in ("chasing", "blocking", ALL):
            lo, hi = r[f"{column}/success_rate_ci"]
            assert lo <= r[f"{column}/success_rate"] <= hi
    assert "delta" not in " ".join(k for k in ref if k.startswith(ALL + "/delta"))
    assert lin["changes"] == "schedule.name=linear"


def test_the_bootstrap_widens_with_the_spread_between_seeds():
    rng = np.random.default_rng(0)
    same = bootstrap_seed_means(np.array([[50, 100], [50, 100], [50, 100]]), 4000, rng)
    spread = bootstrap_seed_means(np.array([[10, 100], [50, 100], [90, 100]]), 4000, rng)
    assert same.mean() == pytest.approx(0.5, abs=0.01) and spread.mean() == pytest.approx(0.5, abs=0.02)
    assert np.std(spread) > 3 * np.std(same)


def test_config_difference_leaves_out_seeds_and_bookkeeping():
    ref = {"seed": 0, "name": "a", "algo": {"lr": 1e-4, "epochs": 3}, "logger": {"name": "csv"}}
    other = {"seed": 2, "name": "b", "algo": {"lr": 5e-5, "epochs": 3}, "logger": {"name": "none"}}
    assert config_difference(other, ref) == "algo.lr=5e-05"
    # Runs from before env.tune_allocator existed compare equal to runs with it.
    assert config_difference({**ref, "env": {"tune_allocator": True}}, ref) == "-"
    assert config_difference(ref, ref) == "-"


def _cli(args: list[str], cwd: Path, timeout: int = 170) -> subprocess.CompletedProcess:
    env = dict(os.environ, OMP_NUM_THREADS="1", WANDB_MODE="offline")
    return subprocess.run(
        [sys.executable, "-m", *args], capture_output=True, text=True, env=env, timeout=timeout, cwd=cwd
    )


@pytest.mark.timeout(240)
def test_a_tiny_ablation_sweep_is_read_and_evaluated_through_the_cli(tmp_path):
    sweep = tmp_path / "sweep"
    tiny = [t for t in TINY if not t.startswith(("iterations", "eval_episodes"))]
    train = _cli(
        [
            "navrl.cli.train",
            "-m",
            *tiny,
            "experiment=ablation",
            "iterations=1",
            "eval_episodes=2",
            "ablation=reference,discrete",
            "seed=0",
            f"hydra.sweep.dir={sweep}",
        ],
        tmp_path,
    )
    assert train.returncode == 0, train.stderr[-3000:]
    # An unfinished job (no policy.pt) is reported, never silently dropped.
    unfinished = sweep / "ablation=linear,seed=0"
    (unfinished / ".hydra").mkdir(parents=True)
    for name in ("overrides.yaml", "config.yaml"):
        src = next(sweep.glob("ablation=discrete*")) / ".hydra" / name
        (unfinished / ".hydra" / name).write_text(src.read_text().replace("discrete", "linear"))
    out_dir = tmp_path / "study"
    study_args = [
        "navrl.cli.study",
        "ablation",
        f"sweep_dir={sweep}",
        "scenarios=[chasing,blocking]",
        "episodes=4",
        "adversary_policy=straight",
        "env.compile=false",
        "bootstrap_samples=50",
        f"hydra.run.dir={out_dir}",
    ]
    study = _cli(study_args, tmp_path)
    assert study.returncode == 0, study.stderr[-3000:]
    payload = json.loads((out_dir / "ablation.json").read_text())
    rows = {r["row"]: r for r in payload["rows"]}
    assert list(rows) == ["reference", "discrete"]
    assert rows["reference"]["seeds"] == [0] and rows["discrete"][f"{ALL}/episodes"] == 8
    assert "schedule.name=discrete" in rows["discrete"]["changes"]
    assert len(payload["unfinished"]) == 1 and "linear" in payload["unfinished"][0]
    assert "| discrete | 1 |" in study.stdout and "Not finished" in study.stdout
    assert (out_dir / "figures" / "ablation.png").stat().st_size > 0
    assert (out_dir / "ablation.csv").read_text().count("\n") == 1 + 2 * 2
    # A second study with the same settings reads the cached counts instead of evaluating again.
    caches = sorted((next(sweep.glob("ablation=discrete*")) / "ablation_eval").glob("*.json"))
    assert len(caches) == 2
    for cache in caches:
        cache.write_text(json.dumps({"counts": [3, 4]}))
    again = _cli([*study_args[:-1], f"hydra.run.dir={tmp_path / 'again'}"], tmp_path)
    assert again.returncode == 0, again.stderr[-3000:]
    rows = {r["row"]: r for r in json.loads((tmp_path / "again" / "ablation.json").read_text())["rows"]}
    assert rows["discrete"][f"{ALL}/success_rate"] == pytest.approx(0.75)


def test_ablation_without_a_sweep_dir_names_the_key(tmp_path):
    out = _cli(["navrl.cli.study", "ablation", f"sweep_dir={tmp_path / 'nope'}"], tmp_path, timeout=60)
    assert out.returncode == 2 and "sweep_dir" in out.stderr


ROOT = Path(__file__).resolve().parents[2]
ROWS = sorted(p.stem for p in (ROOT / "conf" / "ablation").glob("*.yaml"))


@pytest.mark.parametrize("row", ROWS)
def test_every_ablation_row_composes_validates_and_keeps_the_frame_budget(row):
    from navrl.config import load, to_train_config

    cfg = to_train_config(load("train.yaml", ["experiment=ablation", f"ablation={row}"]))
    assert cfg.total_frames == 163_840, row  # every row trains on the same number of frames
    expected = {
        "discrete": ("schedule.name", "discrete"),
        "linear": ("schedule.name", "linear"),
        "constant_tau1": ("schedule.name", "constant"),
        "no_adversaries": ("scenario.n_adversaries", 0),
        "chasing_only": ("scenario.paradigms", ["chasing"]),
        "blocking_only": ("scenario.paradigms", ["blocking"]),
        "crossing_only": ("scenario.paradigms", ["crossing"]),
        "adversary_conv": ("model.adversary_network", "conv"),
        "ppo_paper": ("algo.lr", 5e-5),
        "reference": ("schedule.name", "sigmoid"),
        "scripted_opponents": ("env.opponents.scripted_fraction", 0.4),
        "tau_rehearsal": ("env.opponents.tau_rehearsal", 0.25),
        "privileged_critic": ("model.privileged_critic", True),
        "privileged_actor": ("model.privileged_actor", True),
        "robust": ("env.opponents.scripted_fraction", 0.4),
        "scene_rows": ("scene_rows.envs", 8),
        "adversary_pool": ("env.opponents.pool_fraction", 0.2),
        "adversary_slow": ("algo.adversary_lr_scale", 0.25),
        "adversary_freeze": ("algo.adversary_train_until", 0.75),
        "adaptive_schedule": ("schedule.min_success", 0.5),
        "time_penalty": ("env.rewards.time_weight", -0.5),
        "teacher": ("teacher.controller", "oracle_lidar_range"),
        "progress_schedule": ("schedule.gate", "progress"),
    }
    key, value = expected[row]
    node = cfg
    for part in key.split("."):
        node = getattr(node, part)
    assert node == value
    if row != "ppo_paper":
        assert cfg.algo.name == "ppo_tuned"
    if row not in ("no_adversaries", "chasing_only", "blocking_only", "crossing_only"):
        assert cfg.scenario.paradigms == ["chasing", "blocking", "crossing"]


def test_the_ablation_script_trains_every_row_with_three_seeds_then_runs_the_study(tmp_path):
    import shlex

    env = dict(os.environ, NAVRL_DRY_RUN="1", NAVRL_LAUNCHER="joblib", NAVRL_SWEEP_DIR=str(tmp_path / "s"))
    out = subprocess.run(
        ["bash", str(ROOT / "slurm" / "ablation.sh"), "train_device=auto"],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert out.returncode == 0, out.stderr
    train, study = (shlex.split(line) for line in out.stdout.strip().splitlines())
    assert "experiment=ablation" in train and "seed=0,1,2" in train and train.count("-m") == 2
    assert (
        "ablation=glob(*)" in train and "hydra/launcher=joblib" in train and train[-1] == "train_device=auto"
    )
    assert study[study.index("navrl.cli.study") + 1] == "ablation"
    assert f"sweep_dir={tmp_path / 's'}" in study
