"""Checkpoints written atomically (temp file + rename), with a clear error when unusable."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any

import torch

FORMAT = "navrl-checkpoint-v1"


class CheckpointError(RuntimeError):
    """A checkpoint that is corrupt, from another format, or from an incompatible config."""


def save_checkpoint(path: str | os.PathLike, payload: dict[str, Any]) -> Path:
    """Writes ``payload`` to ``path`` atomically; returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    os.close(fd)
    try:
        torch.save({"format": FORMAT, **payload}, tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path


def load_checkpoint(path: str | os.PathLike) -> dict[str, Any]:
    """Reads a checkpoint written by :func:`save_checkpoint` (raises CheckpointError)."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"checkpoint {str(path)!r} does not exist")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=False)
    except Exception as err:
        raise CheckpointError(f"checkpoint {str(path)!r} is corrupt or not a torch file: {err}") from err
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise CheckpointError(f"checkpoint {str(path)!r} is not a {FORMAT} file")
    return payload


def load_modules(modules: dict[str, torch.nn.Module], states: dict[str, dict], source: str) -> None:
    """Loads state dicts into modules, naming the module and the mismatch on failure."""
    for name, module in modules.items():
        if name not in states:
            raise CheckpointError(f"checkpoint {source!r} has no weights for {name!r}")
        try:
            module.load_state_dict(states[name])
        except RuntimeError as err:
            raise CheckpointError(
                f"checkpoint {source!r} does not match this config for {name!r} (different env or model "
                f"settings?): {str(err).splitlines()[0]}"
            ) from err
