"""navrl: collision-free navigation among non-cooperative agents via Markov games."""

from __future__ import annotations

from typing import Any

__version__ = "0.1.0"


def make_env(
    scenario: str = "mixed",
    num_envs: int = 64,
    device: str = "cpu",
    seed: int = 0,
    **overrides: Any,
):
    """Builds a :class:`~navrl.game.NavigationGame` from ``conf/game.yaml`` and scenario presets.

    ``scenario``: chasing, blocking, crossing, mixed, swap6, circle, random (any YAML under
    ``conf/scenario``). ``overrides`` are config keys, dotted (``env.lidar.n_beams=180``) or by leaf
    name when unambiguous (``tau=0.5``, ``n_beams=180``, ``max_steps=400``).
    """
    from navrl.config import apply_overrides, load, to_game_config
    from navrl.game import NavigationGame

    cfg = to_game_config(load("game.yaml", [f"scenario={scenario}", f"num_envs={num_envs}", f"seed={seed}"]))
    cfg.device = device
    if overrides:
        cfg = apply_overrides(cfg, overrides)
    return NavigationGame(cfg)


__all__ = ["__version__", "make_env"]
