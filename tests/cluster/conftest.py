"""Helpers for tests against a real SLURM scheduler (slurm/local-cluster.sh up) and a real podman.

Every test module here sets ``pytestmark = pytest.mark.cluster`` (deselected by the default
``pytest`` run; ``make test-cluster`` runs them) and skips, naming what is missing, where the
scheduler or the container engine is not there.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

# A run that trains in seconds (2 iterations of 6 envs x 16 steps); the env steps eagerly so that no
# test waits for torch.compile on 2 busy cores.
TINY = [
    "collector.envs_per_worker=6",
    "algo.horizon=16",
    "algo.minibatch_size=32",
    "eval_episodes=2",
    "env.compile=false",
    "env.max_steps=40",
    "logger=none",
    "threads=1",
]


def run(cmd: list[str], timeout: float = 60, **kwargs) -> subprocess.CompletedProcess:
    """Runs a command, text output captured, failing the test with its output on a non-zero exit."""
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, **kwargs)
    assert out.returncode == 0, (
        f"{' '.join(cmd)} -> {out.returncode}\n{out.stdout[-2000:]}\n{out.stderr[-3000:]}"
    )
    return out


@pytest.fixture(scope="session")
def slurm():
    """A reachable SLURM controller with an idle or mixed node (else the test skips, saying why)."""
    if shutil.which("sbatch") is None:
        pytest.skip("SLURM is not installed (sudo slurm/local-cluster.sh up)")
    try:
        out = subprocess.run(["sinfo", "-h", "-o", "%T"], capture_output=True, text=True, timeout=20)
    except subprocess.TimeoutExpired:
        pytest.skip("sinfo timed out: no SLURM controller reachable (sudo slurm/local-cluster.sh up)")
    states = out.stdout.split()
    if out.returncode != 0 or not any(s in ("idle", "mixed", "allocated") for s in states):
        pytest.skip(f"no SLURM node in service ({out.stderr.strip() or states}): slurm/local-cluster.sh up")
    return Slurm()


class Slurm:
    """Submits jobs and waits for them, as a user at a login node would."""

    def env(self, **extra: str) -> dict[str, str]:
        """The environment a job inherits (sbatch exports it): this venv's python, offline wandb."""
        return dict(
            os.environ, NAVRL_PYTHON=sys.executable, WANDB_MODE="offline", OMP_NUM_THREADS="1", **extra
        )

    def sbatch(self, args: list[str], env: dict[str, str]) -> str:
        """Submits from the repository root; returns the job id."""
        out = run(["sbatch", "--parsable", *args], cwd=ROOT, env=env)
        return out.stdout.strip().split(";")[0]

    def state(self, job: str) -> str:
        """The job's state as squeue sees it, or (once it left the queue) as sacct recorded it."""
        out = subprocess.run(["squeue", "-h", "-j", job, "-o", "%T"], capture_output=True, text=True)
        if out.returncode == 0 and out.stdout.strip():
            return out.stdout.strip()
        acct = subprocess.run(
            ["sacct", "-n", "-X", "-P", "-j", job, "-o", "State"], capture_output=True, text=True
        )
        return (acct.stdout.strip().splitlines() or ["GONE"])[-1].split()[0]

    def wait(self, job: str, timeout: float) -> str:
        """Waits until the job has ended; returns its final state (COMPLETED, FAILED, ...)."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            state = self.state(job)
            if state not in ("PENDING", "RUNNING", "CONFIGURING", "COMPLETING", "REQUEUED", "RESIZING",
                             "SUSPENDED", "REQUEUE_HOLD", "REQUEUE_FED"):  # fmt: skip
                return state
            time.sleep(1)
        subprocess.run(["scancel", job])
        pytest.fail(f"job {job} still {self.state(job)} after {timeout:.0f} s")

    def wait_for(self, what: str, predicate, timeout: float, job: str | None = None) -> None:
        """Polls ``predicate`` every 0.5 s; fails naming ``what`` (and cancels ``job``) on timeout."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if predicate():
                return
            time.sleep(0.5)
        if job:
            subprocess.run(["scancel", job])
        pytest.fail(f"{what} not seen within {timeout:.0f} s")


# Resources of every test job on a 2-CPU node: the template's #SBATCH lines ask for a GPU and 64G.
SMALL_JOB = ["--gpus-per-node=0", "--mem=3G", "--time=20"]


def podman_env() -> dict[str, str]:
    """Podman's environment: docker/podman-local.conf on restricted hosts like the development VM."""
    env = dict(os.environ)
    if "CONTAINERS_CONF" not in env and _restricted_host():
        env["CONTAINERS_CONF"] = str(ROOT / "docker" / "podman-local.conf")
    return env


def _restricted_host() -> bool:
    """crun on a cgroup v1/v2 hybrid host, or hard rlimits below podman's defaults."""
    import resource

    info = subprocess.run(
        ["podman", "info", "--format", "{{.Host.OCIRuntime.Name}}"], capture_output=True, text=True
    )
    hybrid = info.stdout.strip() == "crun" and Path("/sys/fs/cgroup/unified").exists()
    return hybrid or resource.getrlimit(resource.RLIMIT_NOFILE)[1] < 1048576


IMAGE = os.environ.get("NAVRL_TEST_IMAGE", "localhost/navrl:cpu")


@pytest.fixture(scope="session")
def image():
    """The navrl image built from docker/Dockerfile (podman build; see README "In a container")."""
    if shutil.which("podman") is None:
        pytest.skip("podman is not installed (apt-get install podman runc)")
    env = podman_env()
    if subprocess.run(["podman", "image", "exists", IMAGE], env=env).returncode != 0:
        pytest.skip(f"image {IMAGE} not built: make image (docker/build-base.sh, then podman build)")
    return IMAGE, env
