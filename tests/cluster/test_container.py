"""The image built from docker/Dockerfile, for real (podman): trains and evaluates as its non-root
user, with torch.compile working inside; `podman stop` ends a training run with a checkpoint; the
sbatch template runs a job in it."""

from __future__ import annotations

import json
import os
import subprocess
import time

import pytest

from navrl.training.checkpoint import load_checkpoint
from tests.cluster.conftest import SMALL_JOB, TINY, run

UID = 1000  # the image's navrl user (docker/Dockerfile ARG UID)

# Jobs and image runs take minutes on 2 busy cores: beyond the suite's 600 s per test.
pytestmark = [pytest.mark.cluster, pytest.mark.timeout(1800)]


def _outputs(tmp_path):
    """A host folder the image's user may write (mounted at /app/outputs)."""
    out = tmp_path / "outputs"
    out.mkdir()
    os.chown(out, UID, UID)
    return out


def test_image_trains_and_evaluates_as_its_user(image, tmp_path):
    name, env = image
    out = _outputs(tmp_path)
    mount = ["-v", f"{out}:/app/outputs"]
    who = run(["podman", "run", "--rm", "--entrypoint", "id", name, "-u"], env=env).stdout.strip()
    assert who == str(UID)
    # The image's defaults: env.compile=true, so this also proves the toolchain inside works
    # (no final evaluation: its other batch size would compile the step a second time).
    container = f"navrl-train-{os.getpid()}"
    try:
        train = run(
            ["podman", "run", "--rm", "--name", container, *mount, name, "experiment=quick", "iterations=2",
             "eval_episodes=0", "logger=none", "hydra.run.dir=/app/outputs/quick"],
            timeout=1700, env=env,
        )  # fmt: skip
    finally:
        subprocess.run(["podman", "rm", "-f", "-t", "0", container], capture_output=True, env=env)
    assert "torch.compile cannot build" not in train.stderr, train.stderr[-2000:]
    run_dir = out / "quick"
    payload = load_checkpoint(run_dir / "checkpoints" / "last.pt")
    assert payload["iteration"] == 2
    assert (run_dir / "policy.pt").stat().st_uid == UID
    evaluation = run(
        ["podman", "run", "--rm", *mount, "--entrypoint", "navrl-eval", name,
         "controllers=[/app/outputs/quick/policy.pt,straight]", "scenarios=[chasing]", "episodes=2",
         "figures=false", "env.compile=false", "hydra.run.dir=/app/outputs/eval"],
        timeout=900, env=env,
    )  # fmt: skip
    assert "policy" in evaluation.stdout and "straight" in evaluation.stdout, evaluation.stdout[-2000:]
    assert any((out / "eval").glob("*.json")), list((out / "eval").iterdir())


def test_podman_stop_checkpoints_on_the_way_out(image, tmp_path):
    name, env = image
    out = _outputs(tmp_path)
    container = f"navrl-stop-{os.getpid()}"
    # checkpoint_every beyond the run: a checkpoint can only come from the SIGTERM path.
    run(
        ["podman", "run", "-d", "--name", container, "-v", f"{out}:/app/outputs", name,
         "experiment=quick", "iterations=400", "checkpoint_every=1000", *TINY,
         "hydra.run.dir=/app/outputs/run"],
        env=env,
    )  # fmt: skip
    try:
        end = time.monotonic() + 600
        logs = ""
        while "2/400" not in logs:  # tqdm's bar: at least one whole iteration done
            assert time.monotonic() < end, f"no training progress in 600 s:\n{logs[-2000:]}"
            time.sleep(1)
            logs = subprocess.run(
                ["podman", "logs", container], capture_output=True, text=True, env=env
            ).stderr
        start = time.monotonic()
        run(["podman", "stop", "-t", "10", container], timeout=60, env=env)
        took = time.monotonic() - start
        code = run(
            ["podman", "inspect", "--format", "{{.State.ExitCode}}", container], env=env
        ).stdout.strip()
        logs = subprocess.run(["podman", "logs", container], capture_output=True, text=True, env=env)
    finally:
        subprocess.run(["podman", "rm", "-f", "-t", "0", container], capture_output=True, env=env)
    # 137: podman's SIGKILL after the 10 s grace, i.e. SIGTERM was ignored or the exit too slow.
    assert code == "0", f"exit code {code} after {took:.1f} s:\n{logs.stdout[-1000:]}\n{logs.stderr[-2000:]}"
    assert took < 10, f"podman stop took {took:.1f} s (target: within 10 s)"
    assert "stopped by SIGTERM" in logs.stdout, logs.stdout[-2000:]
    payload = load_checkpoint(out / "run" / "checkpoints" / "last.pt")
    assert 2 <= payload["iteration"] < 400
    assert json.loads((out / "run" / "summary.json").read_text())["interrupted"] == "SIGTERM"


def test_sbatch_template_runs_a_job_in_the_image(slurm, image, tmp_path):
    name, env = image
    run_dir = tmp_path / "run"
    log = tmp_path / "job.out"
    engine = {k: v for k, v in env.items() if k == "CONTAINERS_CONF"}
    job_env = slurm.env(
        NAVRL_IMAGE=name,
        NAVRL_EXPERIMENT="quick",
        NAVRL_COLLECTOR="default",
        NAVRL_RUN_DIR=str(run_dir),
        **engine,
    )
    job = slurm.sbatch(
        [*SMALL_JOB, "--cpus-per-task=1", f"--output={log}", "slurm/train.sbatch", "iterations=1", *TINY],
        job_env,
    )
    state = slurm.wait(job, timeout=900)
    assert state == "COMPLETED", f"job {job} {state}:\n{log.read_text()[-3000:]}"
    assert load_checkpoint(run_dir / "checkpoints" / "last.pt")["iteration"] == 1
    assert (run_dir / "resolved_config.yaml").is_file() and (run_dir / "git_commit.txt").is_file()
