"""Shipped and exported policies: actors only, rebuilt from the config they were trained with."""

from __future__ import annotations

import dataclasses
import hashlib
from pathlib import Path

import torch
from omegaconf import OmegaConf

from navrl.config.schema import PARADIGMS
from navrl.config.train_schema import TrainConfig, validate_train
from navrl.game import NavigationGame
from navrl.models.builders import make_adversary_actor, make_navigator_actor
from navrl.training.checkpoint import CheckpointError, load_checkpoint, load_modules

PRETRAINED_DIR = Path(__file__).resolve().parents[1] / "pretrained"


def ship(run_dir: str | Path, name: str, dest: str | Path = PRETRAINED_DIR) -> list[Path]:
    """Copies a finished run's actors, config, overrides, summary and curves into ``dest`` as
    ``<name>.*`` (what ``navrl/pretrained`` holds; actors only, no critics or optimisers). The
    actors are the selected iteration's (``best_policy.pt``, see ``validation``) when the run has one."""
    import csv
    import shutil

    run_dir, dest = Path(run_dir), Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    out = [dest / f"{name}.pt"]
    best = run_dir / "best_policy.pt"
    shutil.copyfile(best if best.is_file() else run_dir / "policy.pt", out[0])
    for src, suffix in (
        (".hydra/config.yaml", ".config.yaml"),
        (".hydra/overrides.yaml", ".overrides.yaml"),
        ("summary.json", ".summary.json"),
        ("curves.png", ".curves.png"),
    ):
        if (run_dir / src).is_file():
            out.append(dest / f"{name}{suffix}")
            shutil.copyfile(run_dir / src, out[-1])
    history = load_checkpoint(run_dir / "checkpoints" / "last.pt").get("history", [])
    if history:
        out.append(dest / f"{name}.history.csv")
        keys = sorted({k for h in history for k in h})
        with out[-1].open("w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=keys)
            writer.writeheader()
            writer.writerows(history)
    return out


def available() -> list[str]:
    """Names of the policies shipped in ``navrl/pretrained``."""
    return sorted(p.stem for p in PRETRAINED_DIR.glob("*.pt"))


def pretrained_path(name: str) -> Path | None:
    """The file of a shipped name: ``navrl_discrete`` -> ``navrl/pretrained/navrl_discrete.pt``,
    ``suite/cotrained_discrete`` -> ``navrl/pretrained/suite/cotrained_discrete.pt``; None where no
    such file is shipped (or the name is a path, absolute or leaving the folder)."""
    parts = Path(name).parts
    if not parts or name.endswith(".pt") or Path(name).is_absolute() or ".." in parts:
        return None
    path = PRETRAINED_DIR.joinpath(*parts[:-1], f"{parts[-1]}.pt")
    return path if path.is_file() else None


def policy_file(name_or_path: str | Path) -> Path:
    """The file of a shipped name (no suffix: ``navrl_discrete``) or a ``policy.pt`` path; a name
    that is not shipped raises CheckpointError listing the shipped ones."""
    path = Path(name_or_path)
    if path.suffix:
        return path
    shipped = pretrained_path(str(name_or_path))
    if shipped is None:
        raise CheckpointError(f"no shipped policy {str(name_or_path)!r}; available: {available()}")
    return shipped


def write_adversaries_only(source: str | Path, dest: str | Path) -> Path:
    """Writes the adversary actor of a policy (a shipped name or a ``.pt`` path) with its config to
    ``dest``: what an adversary set needs, a tenth of the file (no navigator actor). Loading it
    gives the same adversary weights bit for bit."""
    from navrl.training.checkpoint import save_checkpoint

    path = pretrained_path(str(source)) or Path(source)
    payload = load_checkpoint(path)
    if "adversary_actor" not in payload.get("modules", {}):
        raise CheckpointError(f"{str(source)!r} has no adversary actor to keep")
    dest = Path(dest)
    dest.parent.mkdir(parents=True, exist_ok=True)
    save_checkpoint(
        dest,
        {
            "config": payload["config"],
            "modules": {"adversary_actor": payload["modules"]["adversary_actor"]},
            "source_sha256": hashlib.sha256(path.read_bytes()).hexdigest(),
        },
    )
    return dest


def load_policy(name_or_path: str | Path) -> tuple[dict[str, torch.nn.Module], TrainConfig]:
    """Actors of a shipped name (``navrl_discrete``) or a ``policy.pt`` path, and their config.

    Returns ``({"navigator_actor": ..., "adversary_actor": ...}, config)``; adversaries are absent
    for multi-robot policies, the navigator for files that hold none (best-response adversaries,
    trained against a frozen navigator, and adversaries-only copies: navrl/pretrained/suite/).
    """
    path = policy_file(name_or_path)
    payload = load_checkpoint(path)
    cfg = validate_train(
        OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(TrainConfig), payload["config"]))
    )
    probe = NavigationGame(dataclasses.replace(cfg.game(), num_envs=1))
    obs, act = probe.full_observation_spec, probe.full_action_spec
    actors: dict[str, torch.nn.Module] = {}
    # A file's actors are those it holds: best-response adversaries (``frozen_navigator``) and the
    # suite's adversaries-only copies have no navigator.
    if "navigator_actor" in payload["modules"]:
        actors["navigator_actor"] = make_navigator_actor(obs, act, cfg.model)
    if probe.n_adversaries:
        actors["adversary_actor"] = make_adversary_actor(obs, act, cfg.model, len(PARADIGMS))
    load_modules(actors, payload["modules"], str(path))
    for module in actors.values():
        module.eval()
    return actors, cfg
