"""Evaluation scenarios as data: ``conf/scenario/*.yaml`` presets, or explicit starts, goals, sizes
and controllers per agent (``layout: explicit``), checked before anything runs.

An explicit scenario file (agents ordered navigators first, then adversaries)::

    name: pass_still
    layout: explicit
    paradigm: crossing              # adversary paradigm (rewards, policy routing); with adversaries only
    starts: [[0, -3, 1.5708], [-0.5, 0, 0], [0.5, 0.3, 0], [2, 0, 3.14]]   # [x, y, theta] m, rad
    goals: [[0, 3]]                 # one [x, y] per navigator; n_navigators = len(goals)
    half_sizes: [0.1, 0.2, 0.2, 0.2]  # optional, m; default: the env's sizes at the evaluated tau
    controllers: {navigator: test, adversary: still}   # or one entry per agent

Navigator entries: ``test`` (the controller under evaluation) or a controller name; adversary
entries: ``policy`` (the configured adversary policy), ``still`` or ``straight``. The env places an
explicit scenario exactly, through the reset tensordict (``("state", "pose" | "goal" | "half_size")``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import torch
from omegaconf import OmegaConf
from tensordict import TensorDict

from navrl.config import CONF_DIR
from navrl.config.eval_schema import SCRIPTED_ADVERSARIES
from navrl.config.schema import PARADIGMS, ConfigError, EnvConfig, ScenarioConfig, validate_counts
from navrl.game.aggressiveness import aggressiveness
from navrl.sim.geometry import boxes_outside_arena, boxes_overlap, square_half

TEST = "test"
ADVERSARY_DRIVERS = ("policy", *SCRIPTED_ADVERSARIES)
EXPLICIT_KEYS = ("starts", "goals", "half_sizes", "controllers", "paradigm")


@dataclass
class Placement:
    """Exact starts ``pose [N, 3]`` (m, rad), goals ``[K, 2]`` (m), optional ``half_size [N]`` (m)."""

    pose: torch.Tensor
    goal: torch.Tensor
    half_size: torch.Tensor | None = None


@dataclass
class EvalScenario:
    """A scenario the env understands (``config``), plus explicit placement and who drives whom."""

    name: str
    config: ScenarioConfig
    placement: Placement | None = None
    navigator_drivers: list[str] = field(default_factory=list)  # per navigator: "test" or a name
    adversary_drivers: list[str] = field(default_factory=list)  # per adversary: ADVERSARY_DRIVERS

    @property
    def n_navigators(self) -> int:
        """K, the navigators per row."""
        return 1 if self.config.layout == "adversarial" else self.config.n_navigators

    @property
    def n_adversaries(self) -> int:
        """M, the adversaries per row."""
        return self.config.n_adversaries if self.config.layout == "adversarial" else 0

    def tested(self) -> torch.Tensor:
        """bool ``[K]``: navigators run by the controller under test (the ones that are scored)."""
        return torch.tensor([d == TEST for d in self.navigator_drivers], dtype=torch.bool)

    def reset_td(self, num_envs: int, device: str | torch.device = "cpu") -> TensorDict | None:
        """The reset tensordict placing every row exactly, or None for sampled layouts."""
        if self.placement is None:
            return None
        p = self.placement
        state = {
            "pose": p.pose.to(device).expand(num_envs, -1, -1).clone(),
            "goal": p.goal.to(device).expand(num_envs, -1, -1).clone(),
        }
        if p.half_size is not None:
            state["half_size"] = p.half_size.to(device).expand(num_envs, -1).clone()
        return TensorDict({"state": TensorDict(state, [num_envs])}, [num_envs], device=device)


def scenario_path(name: str) -> Path:
    """The YAML of a scenario name (``conf/scenario/<name>.yaml``) or a path to one."""
    p = Path(name)
    candidates = [p] if p.suffix in (".yaml", ".yml") else []
    candidates.append(CONF_DIR / "scenario" / f"{name}.yaml")
    for c in candidates:
        if c.is_file():
            return c
    raise ConfigError(f"unknown scenario {name!r}; available: {available_scenarios()} or a path to a .yaml")


def available_scenarios() -> list[str]:
    """Scenario names under ``conf/scenario`` (subfolders as ``folder/name``)."""
    root = CONF_DIR / "scenario"
    return sorted(str(p.relative_to(root).with_suffix("")) for p in root.rglob("*.yaml"))


def _structured(name: str, values: dict[str, Any]) -> ScenarioConfig:
    try:  # to_object too: it finds ??? values
        return OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(ScenarioConfig), values))
    except Exception as err:  # omegaconf raises several types; all mean "bad key, type or value"
        raise ConfigError(f"scenario {name!r}: {err}") from err


def _matrix(name: str, key: str, value: Any, width: int) -> torch.Tensor:
    try:
        t = torch.tensor(value, dtype=torch.float32)
    except (TypeError, ValueError) as err:
        raise ConfigError(
            f"scenario {name!r}: {key} must be a list of [{width} numbers], got {value!r}"
        ) from err
    if t.ndim != 2 or t.shape[1] != width or t.shape[0] < 1:
        raise ConfigError(f"scenario {name!r}: {key} must be a non-empty list of [{width} numbers]")
    if not torch.isfinite(t).all():
        raise ConfigError(f"scenario {name!r}: {key} holds NaN or inf")
    return t


def _drivers(name: str, spec: Any, k: int, m: int) -> tuple[list[str], list[str]]:
    if spec is None:
        spec = {}
    if isinstance(spec, dict):
        unknown = set(spec) - {"navigator", "adversary"}
        if unknown:
            raise ConfigError(
                f"scenario {name!r}: controllers keys must be navigator/adversary, got {unknown}"
            )
        nav, adv = [spec.get("navigator", TEST)] * k, [spec.get("adversary", "policy")] * m
    elif not isinstance(spec, list):
        raise ConfigError(
            f"scenario {name!r}: controllers must be {{navigator: ..., adversary: ...}} or a list"
            f" of {k + m} names, got {spec!r}"
        )
    else:
        if len(spec) != k + m:
            raise ConfigError(
                f"scenario {name!r}: controllers has {len(spec)} entries for {k + m} agents"
                f" ({k} navigators, then {m} adversaries)"
            )
        nav, adv = [str(s) for s in spec[:k]], [str(s) for s in spec[k:]]
    for i, d in enumerate(adv):
        if d not in ADVERSARY_DRIVERS:
            raise ConfigError(
                f"scenario {name!r}: adversary agent {k + i} controller {d!r}:"
                f" allowed {list(ADVERSARY_DRIVERS)}"
            )
    if TEST not in nav:
        raise ConfigError(f"scenario {name!r}: no navigator runs the controller under test ({TEST!r})")
    return nav, adv


def _explicit(name: str, raw: dict[str, Any]) -> EvalScenario:
    extra = {k: raw.pop(k) for k in EXPLICIT_KEYS if k in raw}
    raw.pop("layout")
    for key in ("starts", "goals"):
        if key not in extra:
            raise ConfigError(f"scenario {name!r}: layout explicit needs {key!r}")
    pose = _matrix(name, "starts", extra["starts"], 3)
    goal = _matrix(name, "goals", extra["goals"], 2)
    n, k = pose.shape[0], goal.shape[0]
    m = n - k
    if m < 0:
        raise ConfigError(f"scenario {name!r}: {k} goals (one per navigator) but only {n} starts")
    if raw.get("n_navigators", k) != k or raw.get("n_adversaries", m) != m:
        raise ConfigError(
            f"scenario {name!r}: n_navigators/n_adversaries disagree with {k} goals and {n} starts"
        )
    half = None
    if "half_sizes" in extra:
        try:
            half = torch.tensor(extra["half_sizes"], dtype=torch.float32).reshape(-1)
        except (TypeError, ValueError, RuntimeError) as err:
            raise ConfigError(f"scenario {name!r}: half_sizes must be {n} numbers > 0, got {err}") from err
        if half.shape[0] != n or not torch.all((half > 0) & torch.isfinite(half)):
            raise ConfigError(f"scenario {name!r}: half_sizes must be {n} numbers > 0 (one per start)")
    nav, adv = _drivers(name, extra.get("controllers"), k, m)
    if m:
        paradigm = extra.get("paradigm", "chasing")
        if not isinstance(paradigm, str) or paradigm not in PARADIGMS:
            raise ConfigError(f"scenario {name!r}: paradigm {paradigm!r}: allowed {list(PARADIGMS)}")
        if k != 1:
            raise ConfigError(
                f"scenario {name!r}: with adversaries the game has exactly 1 navigator, got {k}"
            )
        values = {**raw, "layout": "adversarial", "paradigms": [paradigm]}
    else:
        values = {**raw, "layout": "random"}  # never sampled: every reset is explicit
    values |= {"name": name, "n_navigators": k, "n_adversaries": m}
    return EvalScenario(name, _structured(name, values), Placement(pose, goal, half), nav, adv)


def load_scenario(name: str, env: EnvConfig | None = None) -> EvalScenario:
    """Reads a scenario by name or path (see the module docstring for ``layout: explicit``); its
    agent counts are checked against ``env`` (default: the default env) before anything is built."""
    path = scenario_path(name)
    try:
        raw = OmegaConf.to_container(OmegaConf.load(path), resolve=True) or {}
    except Exception as err:  # yaml and omegaconf raise many types; all mean "not a valid file"
        raise ConfigError(f"scenario {name!r} ({path}) is not valid YAML: {err}") from err
    if not isinstance(raw, dict):
        raise ConfigError(f"scenario {name!r} ({path}) is not a mapping")
    raw.pop("defaults", None)
    label = str(raw.get("name", path.stem))
    raw["name"] = label
    env = env if env is not None else EnvConfig()
    if raw.get("layout") == "explicit":
        return _explicit(label, raw)
    stray = [k for k in EXPLICIT_KEYS if k in raw]
    if stray:
        raise ConfigError(f"scenario {label!r}: keys {stray} need layout: explicit")
    cfg = _structured(label, raw)
    validate_counts(cfg, env, label)
    k = 1 if cfg.layout == "adversarial" else cfg.n_navigators
    m = cfg.n_adversaries if cfg.layout == "adversarial" else 0
    return EvalScenario(label, cfg, None, [TEST] * k, ["policy"] * m)


def default_half_sizes(scenario: EvalScenario, env: EnvConfig, tau: float) -> torch.Tensor:
    """Footprint half sizes ``[N]`` (m) the env gives at ``tau``: navigators, then adversaries."""
    k, m = scenario.n_navigators, scenario.n_adversaries
    nav = torch.full((k,), env.limits.navigator_half_size)
    side = aggressiveness(torch.tensor([float(tau)]), env.aggressiveness).side
    return torch.cat((nav, (side / 2).expand(m)))


def check_placement(scenario: EvalScenario, env: EnvConfig, tau: float) -> None:
    """Raises ConfigError naming the scenario and the agents whose explicit starts overlap each
    other or a wall, or whose goals lie outside the arena."""
    p = scenario.placement
    if p is None:
        return
    half = p.half_size if p.half_size is not None else default_half_sizes(scenario, env, tau)
    xy, th, box = p.pose[:, :2], p.pose[:, 2], square_half(half)
    pair = boxes_overlap(xy, th, box, xy, th, box)
    pair &= ~torch.eye(xy.shape[0], dtype=torch.bool)
    pair = torch.triu(pair)
    if pair.any():
        clashes = ", ".join(f"{i} and {j}" for i, j in pair.nonzero().tolist())
        raise ConfigError(
            f"scenario {scenario.name!r}: the starts of agents {clashes}"
            " overlap (agents are numbered navigators first, from 0)"
        )
    obstacles = env.arena.obstacles
    if obstacles:
        centre = torch.tensor([[o.x, o.y] for o in obstacles])
        angle = torch.tensor([o.angle for o in obstacles])
        extent = torch.tensor([[o.half_x, o.half_y] for o in obstacles])
        hit = boxes_overlap(xy, th, box, centre, angle, extent).any(-1)
        if hit.any():
            raise ConfigError(
                f"scenario {scenario.name!r}: agents {hit.nonzero().flatten().tolist()} start on an"
                " obstacle (env.arena.obstacles)"
            )
    arena_half = env.arena.size / 2
    walls = boxes_outside_arena(xy, th, box, arena_half)
    if walls.any():
        raise ConfigError(
            f"scenario {scenario.name!r}: agents {walls.nonzero().flatten().tolist()} start touching"
            f" or outside the walls (|x|, |y| < {arena_half} m)"
        )
    out = (p.goal.abs() >= arena_half).any(-1)
    if out.any():
        raise ConfigError(
            f"scenario {scenario.name!r}: goals of navigators {out.nonzero().flatten().tolist()}"
            f" lie outside the arena (|x|, |y| < {arena_half} m)"
        )


def with_adversaries(scenario: EvalScenario, n_adversaries: int | None) -> EvalScenario:
    """The scenario with ``n_adversaries`` adversaries (None: unchanged), all driven as before.

    Only sampled adversarial layouts can be resized (the layout places any M; it raises a
    LayoutError when they cannot fit); explicit placements and multi-robot layouts raise ConfigError.
    """
    if n_adversaries is None or n_adversaries == scenario.n_adversaries:
        return scenario
    what = f"n_adversaries={n_adversaries}: scenario {scenario.name!r}"
    if scenario.config.layout != "adversarial":
        raise ConfigError(f"{what} has no adversaries (layout {scenario.config.layout!r})")
    if scenario.placement is not None:
        raise ConfigError(f"{what} places its agents explicitly: give it as many starts instead")
    drivers = list(dict.fromkeys(scenario.adversary_drivers))
    if n_adversaries < 1 or len(drivers) != 1:
        raise ConfigError(f"{what}: allowed an integer >= 1 on a scenario whose adversaries share one driver")
    config = dataclasses.replace(scenario.config, n_adversaries=int(n_adversaries))
    return dataclasses.replace(scenario, config=config, adversary_drivers=drivers * int(n_adversaries))


def with_tau(scenario: EvalScenario, tau: float) -> ScenarioConfig:
    """The scenario's env config at the evaluated ``tau``."""
    if not math.isfinite(tau):
        raise ConfigError(f"invalid tau {tau!r}")
    return dataclasses.replace(scenario.config, tau=float(tau))
