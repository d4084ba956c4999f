"""Checkpoints written atomically (temp file + rename), read as data only, with a clear error
when unusable.

Policy files are shared (pretrained folders, cluster outputs, robots), so reading one must never
run code: files load with ``torch.load(weights_only=True)``, whose unpickler builds only tensors
and plain containers and refuses any other global (a crafted ``__reduce__`` is refused, not run).
"""

from __future__ import annotations

import os
import pickle
import tempfile
from pathlib import Path
from typing import Any

import torch

FORMAT = "navrl-checkpoint-v1"


class CheckpointError(RuntimeError):
    """A checkpoint that is corrupt, from another format, or from an incompatible config."""


def nonfinite_weights(modules: dict[str, dict[str, Any]]) -> list[str]:
    """Names ``module.parameter`` of floating-point tensors holding NaN or inf."""
    return [
        f"{name}.{key}"
        for name, state in modules.items()
        for key, value in state.items()
        if isinstance(value, torch.Tensor) and value.is_floating_point() and not bool(value.isfinite().all())
    ]


def save_checkpoint(path: str | os.PathLike, payload: dict[str, Any]) -> Path:
    """Writes ``payload`` to ``path`` atomically (an existing file is replaced only by a complete
    one, flushed to disk); returns the path. Weights with NaN/inf are refused (CheckpointError):
    the file already there stays the last good one."""
    path = Path(path)
    bad = nonfinite_weights(payload.get("modules", {}))
    if bad:
        raise CheckpointError(
            f"refusing to write {str(path)!r}: non-finite weights in {', '.join(bad[:3])}"
            + (f" and {len(bad) - 3} more" if len(bad) > 3 else "")
        )
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    os.close(fd)
    try:
        torch.save({"format": FORMAT, **payload}, tmp)
        # Durable before visible: after a crash or power loss the name points at a whole file.
        with open(tmp, "rb") as handle:
            os.fsync(handle.fileno())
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
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as err:
        # weights_only refuses globals other than tensors and plain containers: either a crafted
        # file or one written by a tool that pickles objects. Neither is read.
        reason = str(err).strip().splitlines()
        detail = next((line for line in reason if "GLOBAL" in line or "Unsupported" in line), reason[-1])
        raise CheckpointError(
            f"checkpoint {str(path)!r} refused: it holds objects other than tensors and plain data, "
            f"which navrl never unpickles ({detail.strip()})"
        ) from err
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
