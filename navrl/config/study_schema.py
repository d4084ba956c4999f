"""Typed config of ``navrl-study``: an evaluation (EvalConfig) plus what each study kind needs."""

from __future__ import annotations

from dataclasses import dataclass, field

from hydra.core.config_store import ConfigStore

from navrl.config.eval_schema import EvalConfig
from navrl.config.schema import fail

STUDY_KINDS = ("sensitivity", "ablation", "best_response")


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

    @property
    def selected_sweep(self) -> dict[str, list[float]]:
        """The swept values of the selected parameters, in ``parameters`` order."""
        return {p: self.sweep[p] for p in self.parameters}


def validate_study(cfg: StudyConfig) -> StudyConfig:
    """Checks the study's own keys (the evaluation keys are checked by validate_eval)."""
    from pathlib import Path

    from navrl.config.eval_schema import validate_eval

    if cfg.kind not in STUDY_KINDS:
        fail("kind", cfg.kind, f"one of {list(STUDY_KINDS)}")
    if cfg.kind == "sensitivity":
        from navrl.evaluation.sensitivity import check_sweep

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
    validate_eval(cfg)
    return cfg


ConfigStore.instance().store(name="study_schema", node=StudyConfig)
