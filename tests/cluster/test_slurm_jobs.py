"""The cluster path against a real SLURM scheduler: sbatch template, Hydra's SLURM launcher,
preemption with requeue and resume, the ablation script."""

from __future__ import annotations

import json
import subprocess
import time

import pytest
from omegaconf import OmegaConf

from navrl.training.checkpoint import load_checkpoint
from tests.cluster.conftest import ROOT, SMALL_JOB, TINY, run

# Jobs and image runs take minutes on 2 busy cores: beyond the suite's 600 s per test.
pytestmark = [pytest.mark.cluster, pytest.mark.timeout(1800)]


def _checkpoint(path):
    return load_checkpoint(path)


def test_sbatch_template_distributed_run(slurm, tmp_path):
    """slurm/train.sbatch, collector=distributed with 2 ranks: trains, records commit and config."""
    run_dir = tmp_path / "run"
    env = slurm.env(NAVRL_EXPERIMENT="quick", NAVRL_WORKERS="2", NAVRL_RUN_DIR=str(run_dir))
    log = tmp_path / "job.out"
    job = slurm.sbatch(
        [*SMALL_JOB, "--cpus-per-task=2", f"--output={log}", "slurm/train.sbatch", "iterations=2", *TINY], env
    )
    state = slurm.wait(job, timeout=900)
    assert state == "COMPLETED", f"job {job} {state}:\n{log.read_text()[-3000:]}"
    payload = _checkpoint(run_dir / "checkpoints" / "last.pt")
    assert payload["iteration"] == 2 and payload["frames"] > 0
    # The checkout may have moved on while the job ran: the recorded commit is HEAD or before it.
    commit = (run_dir / "git_commit.txt").read_text().strip()
    assert len(commit) == 40
    run(["git", "merge-base", "--is-ancestor", commit, "HEAD"], cwd=ROOT)
    cfg = OmegaConf.load(run_dir / "resolved_config.yaml")
    assert (cfg.name, cfg.iterations, cfg.collector.kind, cfg.collector.workers) == (
        "quick",
        2,
        "distributed",
        2,
    )
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["iterations"] == 2 and not summary.get("interrupted")
    assert (run_dir / "policy.pt").is_file()


def test_hydra_sweep_through_slurm_launcher(slurm, tmp_path):
    """navrl-train -m hydra/launcher=slurm seed=0,1: two SLURM jobs (submitit), both run dirs whole."""
    sweep = tmp_path / "sweep"
    cmd = [
        slurm.env()["NAVRL_PYTHON"], "-m", "navrl.cli.train", "-m", "hydra/launcher=slurm", "seed=0,1",
        "iterations=1", *TINY, f"hydra.sweep.dir={sweep}", "hydra.launcher.cpus_per_task=1",
        "hydra.launcher.mem_gb=1", "hydra.launcher.timeout_min=20",
    ]  # fmt: skip
    run(cmd, timeout=900, cwd=ROOT, env=slurm.env())
    runs = [p for p in sweep.iterdir() if (p / ".hydra").is_dir()]
    seeds = {OmegaConf.load(p / ".hydra" / "config.yaml").seed: p for p in runs}
    assert sorted(seeds) == [0, 1] and len(runs) == 2, list(sweep.iterdir())
    for run_dir in runs:
        assert _checkpoint(run_dir / "checkpoints" / "last.pt")["iteration"] == 1
        assert json.loads((run_dir / "summary.json").read_text())["iterations"] == 1
        assert (run_dir / "policy.pt").is_file()
    # Each run was its own SLURM job (a task of one job array): submitit's folder per task holds
    # the result it collected.
    tasks = sorted(
        p.name.split("_")[1] for p in (sweep / ".submitit").glob("*_*") if list(p.glob("*_result.pkl"))
    )
    assert tasks == ["0", "1"], list((sweep / ".submitit").iterdir())


def test_preempted_job_requeues_and_resumes(slurm, tmp_path):
    """USR1 mid-run (as before a time limit): checkpoint, requeue, resume, same counters as no signal."""
    iterations = 6
    args = [*SMALL_JOB, "--cpus-per-task=1", "slurm/train.sbatch", f"iterations={iterations}",
            "checkpoint_every=1", "eval_episodes=0", *TINY]  # fmt: skip
    runs = {name: tmp_path / name for name in ("preempted", "reference")}
    jobs = {
        name: slurm.sbatch(
            [f"--output={d}.out", *args],
            slurm.env(NAVRL_EXPERIMENT="quick", NAVRL_COLLECTOR="default", NAVRL_RUN_DIR=str(d)),
        )
        for name, d in runs.items()
    }
    last = runs["preempted"] / "checkpoints" / "last.pt"
    job = jobs["preempted"]
    slurm.wait_for("the first checkpoint", last.exists, timeout=600, job=job)
    time.sleep(1)
    signalled_at = _checkpoint(last)["iteration"]
    assert signalled_at < iterations, "the run ended before it could be signalled: raise iterations"
    run(["scancel", "--batch", "--signal=USR1", job])
    for name, j in jobs.items():
        state = slurm.wait(j, timeout=900)
        assert state == "COMPLETED", (
            f"{name} job {j} {state}:\n{(tmp_path / f'{name}.out').read_text()[-3000:]}"
        )
    log = (tmp_path / "preempted.out").read_text()
    # The first start stopped on the signal and requeued itself; the second resumed from last.pt.
    assert "navrl: USR1" in log and f"navrl: requeueing job {job}" in log, log[-3000:]
    assert "restart 0" in log and "restart 1" in log, log[-3000:]
    stopped = [line for line in log.splitlines() if "stopped by SIGTERM after" in line]
    assert len(stopped) == 1, log[-3000:]
    stopped_at = int(stopped[0].split("after ")[1].split()[0])
    assert stopped_at >= signalled_at, "iterations finished before the signal were lost"
    restart = _restart_count(job)
    assert restart == 1
    final, reference = _checkpoint(last), _checkpoint(runs["reference"] / "checkpoints" / "last.pt")
    assert (
        (final["iteration"], final["frames"])
        == (reference["iteration"], reference["frames"])
        == (
            iterations,
            reference["frames"],
        )
    )
    assert OmegaConf.load(runs["preempted"] / "resolved_config.yaml").resume is None
    cfg = OmegaConf.load(runs["preempted"] / "resolved_config.restart1.yaml")
    assert cfg.resume == str(last), "the requeued job did not resume from the checkpoint"
    assert (runs["preempted"] / "git_commit.restart1.txt").is_file()
    assert json.loads((runs["preempted"] / "summary.json").read_text())["iterations"] == iterations


def _restart_count(job: str) -> int:
    out = subprocess.run(["scontrol", "show", "job", job], capture_output=True, text=True).stdout
    if "Restarts=" in out:
        return int(out.split("Restarts=")[1].split()[0])
    # Gone from the controller's memory: accounting keeps one row per start.
    acct = subprocess.run(
        ["sacct", "-n", "-X", "-D", "-P", "-j", job, "-o", "JobID"], capture_output=True, text=True
    )
    return len(acct.stdout.split()) - 1


def test_ablation_script_on_the_cluster(slurm, tmp_path):
    """slurm/ablation.sh: 2 rows x 1 seed as SLURM jobs, then navrl-study ablation over them."""
    sweep = tmp_path / "ablation"
    env = slurm.env(
        NAVRL_LAUNCHER="slurm",
        NAVRL_SEEDS="0",
        NAVRL_ROWS="reference,no_adversaries",
        NAVRL_SWEEP_DIR=str(sweep),
        NAVRL_STUDY_ARGS="episodes=2",
    )
    overrides = ["iterations=1", *TINY, "hydra.launcher.cpus_per_task=1", "hydra.launcher.mem_gb=1"]
    out = run(["bash", "slurm/ablation.sh", *overrides], timeout=1200, cwd=ROOT, env=env)
    study = sweep / "study"
    runs = [p for p in sweep.iterdir() if (p / ".hydra").is_dir() and p != study]
    rows = {
        o for p in runs for o in OmegaConf.load(p / ".hydra" / "overrides.yaml") if o.startswith("ablation=")
    }
    assert rows == {"ablation=reference", "ablation=no_adversaries"}, out.stdout[-2000:]
    for run_dir in runs:
        assert _checkpoint(run_dir / "checkpoints" / "last.pt")["iteration"] == 1
        assert (run_dir / "policy.pt").is_file()
    assert (study / "ablation.md").is_file(), f"no study results in {study}: {out.stdout[-2000:]}"
    text = (study / "ablation.json").read_text()
    assert "reference" in text and "no_adversaries" in text
