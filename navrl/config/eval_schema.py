"""Typed schema of ``conf/eval.yaml`` (``navrl-eval``): which cells to run and how to measure them."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from hydra.core.config_store import ConfigStore

from navrl.config.schema import SCRIPTED_STRATEGIES, EnvConfig, fail, steps_in, validate_env, validated_once

# Adversary drivers that need no checkpoint: zero action, chase the protagonist in a straight line,
# or a scripted strategy with exact positions (navrl/game/scripted.py) at the row's v_max(tau).
SCRIPTED_ADVERSARIES = ("straight", *SCRIPTED_STRATEGIES)  # "still" is one of the strategies


@dataclass
class EvalConfig:
    """An evaluation: every scenario x controller cell, ``episodes`` seeded episodes each."""

    env: EnvConfig = field(default_factory=EnvConfig)
    controllers: list[str] = field(default_factory=lambda: ["straight"])
    scenarios: list[str] = field(default_factory=lambda: ["swap6"])
    # Options per controller name, passed to its factory (e.g. {orca: {time_horizon: 2.0}}).
    controller_options: dict[str, Any] = field(default_factory=dict)
    episodes: int = 200
    seed: int = 0
    # Simulated seconds before an episode counts as a timeout (replaces env.max_steps).
    time_limit: float = 60.0
    # Adversaries: a shipped name / policy.pt path, or one of SCRIPTED_ADVERSARIES.
    adversary_policy: str = "suite/cotrained_discrete"  # pinned, as conf/eval.yaml (re-ships move nothing)
    adversary_deterministic: bool = False
    navigator_deterministic: bool = True
    tau: float = 1.0
    # Adversaries per row of every sampled adversarial scenario (null: each scenario's own count);
    # a learned adversary policy then sees its nearest trained-with number of fellow adversaries.
    n_adversaries: int | None = None
    # Uniform +-start_jitter (m) on every start x, y (seeded): fixed layouts (swap6, circle, explicit)
    # otherwise repeat one episode `episodes` times for deterministic controllers.
    start_jitter: float = 0.0
    # Reference speed (m/s) of the straight-line time lower bound.
    v_ref: float = 1.0
    ci_level: float = 0.95
    bootstrap_samples: int = 2000
    # Rows per cell whose poses are kept for trajectory plots and GIFs (saved to trajectories.npz).
    keep_rows: int = 1
    figures: bool = True
    gif: bool = False
    gif_stride: int = 2  # env steps per GIF frame
    footprint_every: float = 1.0  # s between footprints in trajectory plots
    # Fig. 4: schedule -> candidate training histories (first existing file is used).
    reward_logs: dict[str, list[str]] = field(default_factory=dict)
    device: str = "cpu"

    @property
    def max_steps(self) -> int:
        """The time limit in env steps."""
        return steps_in(self.time_limit, self.env.dt)


@validated_once
def validate_eval(cfg: EvalConfig) -> EvalConfig:
    """Checks every EvalConfig value (raises ConfigError naming the key and what is allowed)."""
    validate_env(cfg.env)
    if not cfg.controllers:
        fail("controllers", cfg.controllers, "a non-empty list of controller names or policy.pt paths")
    if not cfg.scenarios:
        fail("scenarios", cfg.scenarios, "a non-empty list of scenario names (conf/scenario/*.yaml)")
    for key in ("controllers", "scenarios"):
        values = list(getattr(cfg, key))
        for i, value in enumerate(values):
            if not isinstance(value, str) or not value:
                fail(f"{key}[{i}]", value, "a non-empty name or path")
        if len(set(values)) != len(values):
            fail(key, values, "no duplicates")
    if cfg.episodes < 1:
        fail("episodes", cfg.episodes, "an integer >= 1")
    if not (math.isfinite(cfg.time_limit) and cfg.time_limit > 0):
        fail("time_limit", cfg.time_limit, "(0, inf) seconds")
    if not 0 <= cfg.tau <= 1:
        fail("tau", cfg.tau, "[0, 1]")
    if cfg.n_adversaries is not None and cfg.n_adversaries < 1:
        fail("n_adversaries", cfg.n_adversaries, "null or an integer >= 1")
    if not (math.isfinite(cfg.start_jitter) and cfg.start_jitter >= 0):
        fail("start_jitter", cfg.start_jitter, "[0, inf) m")
    if not cfg.v_ref > 0:
        fail("v_ref", cfg.v_ref, "(0, inf) m/s")
    if not 0 < cfg.ci_level < 1:
        fail("ci_level", cfg.ci_level, "(0, 1)")
    if cfg.bootstrap_samples < 10:
        fail("bootstrap_samples", cfg.bootstrap_samples, "an integer >= 10")
    if cfg.keep_rows < 0 or cfg.keep_rows > cfg.episodes:
        fail("keep_rows", cfg.keep_rows, f"an integer in [0, episodes={cfg.episodes}]")
    if cfg.gif and cfg.keep_rows < 1:
        fail("keep_rows", cfg.keep_rows, ">= 1 when gif=true")
    if cfg.gif_stride < 1:
        fail("gif_stride", cfg.gif_stride, "an integer >= 1")
    if not cfg.footprint_every > 0:
        fail("footprint_every", cfg.footprint_every, "(0, inf) seconds")
    if not (cfg.device == "cpu" or cfg.device.startswith(("cuda", "mps"))):
        fail("device", cfg.device, "'cpu', 'cuda', 'cuda:N' or 'mps'")
    unknown = set(cfg.controller_options) - set(cfg.controllers)
    if unknown:
        fail("controller_options", sorted(unknown), f"keys among controllers {list(cfg.controllers)}")
    return cfg


def register_eval_config() -> None:
    """Registers the schema in Hydra's ConfigStore as ``eval_schema``."""
    ConfigStore.instance().store(name="eval_schema", node=EvalConfig)


register_eval_config()
