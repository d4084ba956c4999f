"""The Dockerfiles without a Docker engine: what they copy exists, they install what pyproject pins,
run navrl-train as a non-root user, and the README's build/run commands use them."""

from __future__ import annotations

import fnmatch
import re
import shlex
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCKERFILES = [ROOT / "docker" / "Dockerfile", ROOT / "docker" / "Dockerfile.cuda"]


def instructions(path: Path) -> list[tuple[str, str]]:
    """(INSTRUCTION, arguments) pairs, continuation lines joined, comments dropped."""
    lines = [line for line in path.read_text().splitlines() if not line.lstrip().startswith("#")]
    joined = re.sub(r"\\\n", " ", "\n".join(lines))
    out = []
    for line in joined.splitlines():
        if line.strip():
            word, _, rest = line.strip().partition(" ")
            out.append((word.upper(), rest.strip()))
    return out


def _of(path: Path, kind: str) -> list[str]:
    return [args for word, args in instructions(path) if word == kind]


def _copy_sources(args: str) -> list[str]:
    parts = [p for p in shlex.split(args) if not p.startswith("--")]
    return parts[:-1]


def _pinned_torch() -> str:
    deps = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]
    return next(d for d in deps if d.startswith("torch=="))


@pytest.mark.parametrize("dockerfile", DOCKERFILES, ids=lambda p: p.name)
def test_dockerfile_structure(dockerfile):
    assert dockerfile.is_file()
    # FROM is a build argument (a registry mirror's image, or docker/build-base.sh's), python by default.
    assert _of(dockerfile, "FROM") == ["${BASE}"]
    assert instructions(dockerfile)[0] == ("ARG", "BASE=python:3.11-slim")
    copies = _of(dockerfile, "COPY")
    sources = [s for args in copies for s in _copy_sources(args)]
    assert sources, "no COPY"
    for source in sources:
        assert (ROOT / source).exists(), f"{dockerfile.name} copies {source}, which is not in the repo"
    # Layer caching: pyproject.toml (and README.md, which it references) before the code.
    assert _copy_sources(copies[0]) == ["pyproject.toml", "README.md"]
    steps = [(w, a) for w, a in instructions(dockerfile) if w in ("COPY", "RUN")]
    first_copy = steps.index(("COPY", copies[0]))
    code_copy = next(i for i, (w, a) in enumerate(steps) if w == "COPY" and "navrl" in _copy_sources(a))
    installs = [i for i, (w, a) in enumerate(steps) if w == "RUN" and "pip install -r" in a]
    assert installs and first_copy < installs[0] < code_copy, "install the dependencies before the code"
    # tini as PID 1 passes SIGTERM on (navrl-train checkpoints); the toolchain torch.compile needs.
    assert _of(dockerfile, "ENTRYPOINT") == ['["/usr/bin/tini", "--", "navrl-train"]']
    apt = " ".join(r for r in _of(dockerfile, "RUN") if "apt-get install" in r)
    assert all(p in apt for p in ("g++", "tini", "libpython3-dev", "Python.h"))
    users = _of(dockerfile, "USER")
    assert users and users[-1] not in ("root", "0"), "the image must run as a non-root user"
    assert any("useradd" in r and users[-1] in r for r in _of(dockerfile, "RUN"))
    env = " ".join(_of(dockerfile, "ENV"))
    assert "WANDB_MODE=offline" in env
    assert any(_pinned_torch() in r for r in _of(dockerfile, "RUN")), "torch pin differs from pyproject"


def test_cpu_image_uses_the_cpu_wheel():
    runs = " ".join(_of(DOCKERFILES[0], "RUN"))
    assert f"--index-url ${{TORCH_INDEX}} {_pinned_torch()}" in runs
    assert "TORCH_INDEX=https://download.pytorch.org/whl/cpu" in _of(DOCKERFILES[0], "ARG")


def test_dockerignore_keeps_the_context_small_but_not_the_sources():
    patterns = [p.strip() for p in (ROOT / ".dockerignore").read_text().splitlines()]
    patterns = [p for p in patterns if p and not p.startswith("#")]
    for needed in (".git", ".venv", "outputs", "multirun", "**/__pycache__", ".pytest_cache"):
        assert needed in patterns
    for dockerfile in DOCKERFILES:
        for args in _of(dockerfile, "COPY"):
            for source in _copy_sources(args):
                assert not any(fnmatch.fnmatch(source, p) for p in patterns), f"{source} is ignored"


def test_readme_commands_use_the_dockerfiles():
    readme = (ROOT / "README.md").read_text()
    assert "## In a container" in readme
    builds = re.findall(r"^\s*docker build .*$", readme, flags=re.M)
    runs = re.findall(r"^\s*docker run .*$", readme, flags=re.M)
    assert builds and runs
    tags = set()
    used = set()
    for line in builds:
        args = shlex.split(line)
        dockerfile = args[args.index("-f") + 1]
        assert (ROOT / dockerfile).is_file(), f"README builds {dockerfile}, which does not exist"
        used.add(ROOT / dockerfile)
        tags.add(args[args.index("-t") + 1])
        assert args[-1] == ".", "build from the repository root (the context the COPY lines assume)"
    assert used == set(DOCKERFILES), "README should build both images"
    for line in runs:
        args = shlex.split(line)
        assert any(t in args for t in tags), f"README runs an image it never builds: {line}"
        assert "$PWD/outputs:/app/outputs" in args, f"README run does not mount outputs: {line}"
    # The commands quoted at the top of each Dockerfile are the README's.
    for dockerfile in DOCKERFILES:
        quoted = re.findall(r"^#\s+(docker (?:build|run) .*)$", dockerfile.read_text(), flags=re.M)
        assert quoted
        for command in quoted:
            assert command in readme, f"{dockerfile.name} quotes a command the README lacks: {command}"
