"""Typed config of ``navrl-study``: an evaluation (EvalConfig) plus what each study kind needs."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from hydra.core.config_store import ConfigStore

from navrl.config.eval_schema import EvalConfig
from navrl.config.schema import ConfigError, fail, validated_once

# The sensitivity study's vocabulary (navrl/evaluation/sensitivity.py applies the points).
AGGRESSIVENESS = ("max_speed", "side", "rho2")
# Swept parameter -> the env.lidar field it sets.
SENSOR = {"lidar_noise": "noise_std", "beam_dropout": "dropout"}
SWEEPABLE = (*AGGRESSIVENESS, "tau", *SENSOR, "n_adversaries")
# Allowed values per parameter: (low, high, low is open, integers only).
_RANGES = {
    "max_speed": (0.0, math.inf, False, False),
    "side": (0.0, math.inf, True, False),
    "rho2": (0.0, math.inf, True, False),
    "tau": (0.0, 1.0, False, False),
    "lidar_noise": (0.0, math.inf, False, False),
    "beam_dropout": (0.0, 1.0, False, False),
    "n_adversaries": (1.0, math.inf, False, True),
}


def check_sweep(sweep: dict[str, list[float]]) -> None:
    """Raises ConfigError unless ``sweep`` maps known parameters to non-empty lists of allowed values."""
    if not sweep:
        raise ConfigError(f"sweep: got {sweep!r}; expected a mapping of {list(SWEEPABLE)} to value lists")
    for name, values in sweep.items():
        if name not in SWEEPABLE:
            raise ConfigError(f"sweep.{name}: unknown parameter; allowed: {list(SWEEPABLE)}")
        if not values:
            raise ConfigError(f"sweep.{name}: got {values!r}; expected a non-empty list of numbers")
        low, high, open_low, integer = _RANGES[name]
        ok = all(
            math.isfinite(v)
            and (v > low if open_low else v >= low)
            and v <= high
            and (not integer or v == int(v))
            for v in values
        )
        if not ok:
            kind = "integers in " if integer else ""
            bracket = "(" if open_low else "["
            raise ConfigError(
                f"sweep.{name}: got {values!r}; allowed {kind}range {bracket}{low:g}, {high:g}]"
            )


STUDY_KINDS = ("sensitivity", "ablation", "best_response", "robust")


# -- best_response: fresh adversaries trained against each frozen controller (navrl/studies/best_response.py).
# Keys the study sets itself (scenario mixed, tau constant at the study's tau, seed, budget, name).
BEST_RESPONSE_OWNED = (
    "scenario",
    "schedule",
    "seed",
    "iterations",
    "name",
    "resume",
    "eval_episodes",
    "algo.train_adversaries",
)


@dataclass
class BestResponseConfig:
    """Training of the best-response adversaries: the same frame budget and seeds for every controller."""

    frames: int = 200_000  # training frames per (controller, seed); rounded up to whole iterations
    seeds: list[int] = field(default_factory=lambda: [0])
    # conf/train.yaml overrides of every best-response run (keys in BEST_RESPONSE_OWNED excepted).
    train_overrides: list[str] = field(default_factory=lambda: ["algo=ppo_tuned"])


def best_response_train_config(study: StudyConfig, seed: int):
    """The TrainConfig of one best-response run: conf/train.yaml + ``train_overrides``, all three
    paradigms mixed, tau constant at ``study.tau``, ``frames`` rounded up to whole iterations, the
    study's env (training keeps its own ``compile`` and ``max_steps``), no evaluation at the end."""
    import dataclasses
    import math

    from navrl.config import load, to_train_config
    from navrl.config.train_schema import validate_train

    br, tau = study.best_response, float(study.tau)
    owned = [
        "scenario=mixed",
        f"scenario.tau={tau}",
        "schedule=constant",
        f"schedule.value={tau}",
        f"seed={seed}",
        "name=best_response",
        "eval_episodes=0",
        "algo.train_adversaries=true",
    ]
    cfg = to_train_config(load("train.yaml", ["logger=none", *br.train_overrides, *owned]))
    iterations = max(1, math.ceil(br.frames / cfg.frames_per_iteration))
    env = dataclasses.replace(study.env, compile=cfg.env.compile, max_steps=cfg.env.max_steps)
    return validate_train(
        dataclasses.replace(cfg, env=env, iterations=iterations, checkpoint_every=iterations)
    )


def validate_best_response(cfg: StudyConfig) -> None:
    """Checks ``best_response.*`` (budget, seeds, overrides that compose and leave the study's keys alone)."""
    from navrl.config.schema import ConfigError

    br = cfg.best_response
    from navrl.config.controller_schema import CELL_ONLY_CONTROLLERS

    cell_only = [c for c in cfg.controllers if c in CELL_ONLY_CONTROLLERS]
    if cell_only:
        fail(
            "controllers",
            cell_only,
            "controllers that can be frozen in a training run (not the evaluation-only planners)",
        )
    if br.frames < 1:
        fail("best_response.frames", br.frames, "an integer >= 1 (training frames per controller and seed)")
    if not br.seeds or len(set(br.seeds)) != len(br.seeds):
        fail("best_response.seeds", br.seeds, "a non-empty list of distinct integer seeds")
    for override in br.train_overrides:
        key = override.lstrip("+~").split("=", 1)[0]
        if any(key == k or key.startswith(f"{k}.") for k in BEST_RESPONSE_OWNED):
            fail(
                "best_response.train_overrides",
                override,
                f"overrides of keys other than {BEST_RESPONSE_OWNED}",
            )
    try:
        best_response_train_config(cfg, br.seeds[0])
    except Exception as err:  # ConfigError, or Hydra's composition errors (unknown option, syntax)
        raise ConfigError(f"best_response.train_overrides={br.train_overrides!r}: {err}") from err


# -- robust: every controller against named adversary sets on the same seeded episodes
# (navrl/studies/robust.py).
SET_KINDS = ("co-trained", "authors", "scripted", "crowd", "held-out", "other")


@dataclass
class AdversarySet:
    """One adversary set of the robustness suite, always at tau = 1 (sizes and perception from
    ``env.aggressiveness`` unless set here)."""

    name: str = ""
    kind: str = "other"  # one of SET_KINDS: how the set is grouped in tables
    adversary_policy: str = "suite/cotrained_discrete"  # a policy with adversaries or a scripted driver
    max_speed: float | None = None  # m/s at tau = 1 (env.aggressiveness.max_speed = [0, v])
    side: float | None = None  # m, square side at tau = 1
    # rho^2 (1/m^2) at tau = 1 per scenario name ("*": every other scenario); learned adversaries only.
    rho2: dict[str, float] = field(default_factory=dict)
    n_adversaries: int | None = None  # adversaries per row (null: the scenario's own)


@dataclass
class SuiteConfig:
    """The robustness suite: the sets, which of them to run, and where cell results are cached."""

    sets: list[AdversarySet] = field(default_factory=list)
    only: list[str] = field(default_factory=list)  # set names to run (empty: every set)
    # Cell results are cached here (null: <run dir>/cells): a rerun with another controller list
    # evaluates only the new cells.
    cache_dir: str | None = None
    # Recipe -> the controllers that are its seeds (each also in `controllers`): the study then
    # adds a row per recipe, the mean over its seeds with an interval that resamples the seeds
    # (``+suite.recipes.pool=[a.pt,b.pt,c.pt] +suite.recipes.scene=[d.pt,e.pt]``: new keys take
    # Hydra's ``+``; the first recipe is the reference of the deltas).
    recipes: dict[str, list[str]] = field(default_factory=dict)
    # Saved results (robust.json of earlier suite runs) to score instead of running cells: the
    # cells of the labels named in `controllers` are joined over them (a suite run in `only` parts);
    # where two files hold the same (set, scenario) cell of a label, the first file's is kept.
    from_results: list[str] = field(default_factory=list)
    # Label -> the name its rows carry in the tables, the figure and robust.json, e.g. a run's
    # file stem -> the name it ships as (``+suite.rename.floor_s1=navrl_robust_dagger``).
    rename: dict[str, str] = field(default_factory=dict)

    @property
    def selected(self) -> list[AdversarySet]:
        """The sets to run, in ``sets`` order."""
        return [s for s in self.sets if not self.only or s.name in self.only]


def validate_suite(cfg: SuiteConfig, prefix: str = "suite") -> None:
    """Checks ``suite.*``: named, distinct sets of known kinds with positive values."""
    import math

    names = [s.name for s in cfg.sets]
    if not cfg.sets:
        fail(f"{prefix}.sets", cfg.sets, "a non-empty list of adversary sets")
    if len(set(names)) != len(names) or not all(names):
        fail(f"{prefix}.sets", names, "distinct, non-empty set names")
    unknown = sorted(set(cfg.only) - set(names))
    if unknown:
        fail(f"{prefix}.only", unknown, f"names among {names}")
    for i, s in enumerate(cfg.sets):
        key = f"{prefix}.sets[{i}]"
        if s.kind not in SET_KINDS:
            fail(f"{key}.kind", s.kind, f"one of {list(SET_KINDS)}")
        for name in ("max_speed", "side"):
            v = getattr(s, name)
            if v is not None and not (math.isfinite(v) and v > 0):
                fail(f"{key}.{name}", v, "null or (0, inf)")
        for scen, v in s.rho2.items():
            if not (math.isfinite(v) and v > 0):
                fail(f"{key}.rho2.{scen}", v, "(0, inf) 1/m^2")
        if s.n_adversaries is not None and s.n_adversaries < 1:
            fail(f"{key}.n_adversaries", s.n_adversaries, "null or an integer >= 1")


@dataclass
class StudyConfig(EvalConfig):
    """A study of ``kind``; the evaluation keys (scenarios, episodes, adversaries, tau) are shared."""

    kind: str = "sensitivity"
    # -- sensitivity: parameter -> values evaluated one at a time.
    sweep: dict[str, list[float]] = field(default_factory=dict)
    # Which entries of `sweep` to run (``parameters=[max_speed]`` runs one).
    parameters: list[str] = field(default_factory=lambda: ["max_speed", "side", "rho2", "tau"])
    # -- ablation: the multirun directory of `navrl-train -m experiment=ablation "ablation=glob(*)"
    # seed=0,1,2` (every sub-directory holding a policy.pt is one run; its `row_key` override names
    # its row) and the row the others are compared with.
    sweep_dir: str | None = None
    row_key: str = "ablation"
    reference_row: str = "reference"
    # -- best_response: see BestResponseConfig (``best_response.frames=150000``).
    best_response: BestResponseConfig = field(default_factory=BestResponseConfig)
    # -- robust: see SuiteConfig (``suite.only=[pursuit_1.0]``, ``suite.cache_dir=...``).
    suite: SuiteConfig = field(default_factory=SuiteConfig)

    @property
    def selected_sweep(self) -> dict[str, list[float]]:
        """The swept values of the selected parameters, in ``parameters`` order."""
        return {p: self.sweep[p] for p in self.parameters}


@validated_once
def validate_study(cfg: StudyConfig) -> StudyConfig:
    """Checks the study's own keys (the evaluation keys are checked by validate_eval)."""
    from pathlib import Path

    from navrl.config.eval_schema import validate_eval

    if cfg.kind not in STUDY_KINDS:
        fail("kind", cfg.kind, f"one of {list(STUDY_KINDS)}")
    if cfg.kind == "sensitivity":
        missing = [p for p in cfg.parameters if p not in cfg.sweep]
        if not cfg.parameters or missing:
            fail("parameters", cfg.parameters, f"a non-empty list of keys of sweep {sorted(cfg.sweep)}")
        check_sweep(cfg.selected_sweep)
    if cfg.kind == "ablation":
        if cfg.sweep_dir is None or not Path(cfg.sweep_dir).is_dir():
            fail("sweep_dir", cfg.sweep_dir, "the directory of an ablation multirun (navrl-train -m ...)")
        if not cfg.row_key:
            fail("row_key", cfg.row_key, "the name of the override that names a run's row, e.g. ablation")
    if cfg.kind == "best_response":
        validate_best_response(cfg)
    if cfg.kind == "robust":
        validate_suite(cfg.suite)
        missing = [p for p in cfg.suite.from_results if not Path(p).is_file()]
        if missing:
            fail("suite.from_results", missing, "robust.json files written by navrl-study robust")
        for old, new in cfg.suite.rename.items():  # the keys are checked against the labels at run time
            if not isinstance(new, str) or not new.strip():
                fail(f"suite.rename.{old}", new, "a non-empty name for that label's rows")
        for name, members in cfg.suite.recipes.items():
            outside = [m for m in members if m not in cfg.controllers]
            if len(members) < 2 or len(set(members)) != len(members) or outside:
                fail(
                    f"suite.recipes.{name}",
                    list(members),
                    "2 or more distinct controllers, each in `controllers`",
                )
    validate_eval(cfg)
    return cfg


ConfigStore.instance().store(name="study_schema", node=StudyConfig)
