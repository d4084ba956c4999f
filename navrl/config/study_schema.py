"""Typed config of ``navrl-study``: an evaluation (EvalConfig) plus what each study kind needs."""

from __future__ import annotations

from dataclasses import dataclass, field

from hydra.core.config_store import ConfigStore

from navrl.config.eval_schema import EvalConfig
from navrl.config.schema import fail

STUDY_KINDS = ("sensitivity", "ablation", "best_response")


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
    validate_eval(cfg)
    return cfg


ConfigStore.instance().store(name="study_schema", node=StudyConfig)
