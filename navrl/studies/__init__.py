"""Robustness studies over trained policies and controllers: ``navrl-study <kind>``.

- ``sensitivity``: one aggressiveness (or sensor) parameter swept at evaluation time
  (navrl/evaluation/sensitivity.py).
- ``ablation``: the runs of a training multirun (conf/ablation/*.yaml rows x seeds) evaluated
  against the same adversaries; one table and one figure (navrl/studies/ablation.py).
- ``best_response``: fresh adversaries trained against each frozen controller
  (navrl/studies/best_response.py).
- ``robust``: every controller against named adversary sets (co-trained, the authors' test
  adversaries, scripted strategies, standing crowds) on the same episodes; a success matrix and a
  robust score per controller (navrl/studies/robust.py).

Each study writes its JSON, CSV/Markdown and figures into the run directory and returns the
Markdown summary the CLI prints.
"""

from __future__ import annotations

from pathlib import Path

from navrl.config.study_schema import StudyConfig


def sensitivity_summary(records: list[dict]) -> str:
    """One Markdown table per swept parameter."""
    from navrl.evaluation.report import markdown_table

    parts = []
    for parameter in dict.fromkeys(r["parameter"] for r in records):
        rows = [
            {**r, "scenario": f"{r['scenario']} {parameter}={r['value']:g}"}
            for r in records
            if r["parameter"] == parameter
        ]
        parts.append(f"## {parameter}\n{markdown_table(rows)}")
    return "\n\n".join(parts)


def run_study(study: StudyConfig, run_dir: str | Path) -> str:
    """Runs the validated study of kind ``study.kind``; returns its Markdown summary."""
    if study.kind == "sensitivity":
        from navrl.evaluation.sensitivity import run_sensitivity

        return sensitivity_summary(run_sensitivity(study, study.selected_sweep, run_dir))
    if study.kind == "ablation":
        from navrl.studies.ablation import run_ablation

        return run_ablation(study, run_dir)
    if study.kind == "best_response":
        from navrl.studies.best_response import run_best_response

        return run_best_response(study, run_dir)
    if study.kind == "robust":
        from navrl.studies.robust import run_robust

        return run_robust(study, run_dir)
    raise ValueError(f"unknown study kind {study.kind!r}")
