"""Best-response adversaries: an exploitability-style score for every controller.

Each controller is frozen (learned policies in the mode they are evaluated in; ORCA, CADRL and
straight are frozen by nature) and fresh adversaries are trained against it with PPO: all three
paradigms mixed, tau constant at the study's ``tau``, the same frame budget and the same seeds for
every controller (``best_response.*``, navrl/config/study_schema.py). The controller is then
evaluated on each adversarial scenario against (a) its own best-response adversaries and (b) the
standard ones (``adversary_policy``), ``episodes`` seeded episodes per cell and seed, the same
episodes (layouts) in both conditions.

Writes into the run directory: ``adversaries/<controller>/seed<s>/policy.pt`` (loadable as
``adversary_policy=<that path>``, with the run's summary and curves), ``best_response.json``,
``best_response.csv``, ``best_response.md`` and ``figures/best_response.png``.
"""

from __future__ import annotations

import copy
import csv
import dataclasses
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from navrl.baselines import available_controllers
from navrl.config.schema import ConfigError
from navrl.config.study_schema import StudyConfig, best_response_train_config
from navrl.evaluation.controllers import build_controller
from navrl.evaluation.report import evaluated_record, json_safe, label
from navrl.evaluation.runner import CellResult, run_cell
from navrl.evaluation.scenarios import EvalScenario
from navrl.evaluation.suite import preflight
from navrl.game.outcomes import SUCCESS, EpisodeRecords
from navrl.training.loop import Trainer

STANDARD, BEST_RESPONSE = "standard", "best_response"
JSON_NAME, CSV_NAME, MD_NAME, FIGURE = (
    "best_response.json",
    "best_response.csv",
    "best_response.md",
    "best_response.png",
)


def adversary_path(run_dir: str | Path, controller: str, seed: int) -> Path:
    """Where the best-response adversaries of ``controller`` (seed ``seed``) are saved."""
    return Path(run_dir) / "adversaries" / label(controller) / f"seed{seed}" / "policy.pt"


def train_best_response(
    study: StudyConfig, controller: str, seed: int, run_dir: str | Path
) -> dict[str, Any]:
    """Trains fresh adversaries against the frozen ``controller``; returns the training summary
    (frames, wall time, frames/s) with ``policy``, the saved adversary policy.pt."""
    cfg = best_response_train_config(study, seed)
    options = study.controller_options.get(controller, {})
    navigator = build_controller(controller, cfg.game(), options, study.navigator_deterministic)
    if controller not in available_controllers():
        # Learned actors are cached and shared with the evaluation: the run gets its own copy.
        navigator = copy.deepcopy(navigator)
    out_dir = adversary_path(run_dir, controller, seed).parent
    summary = Trainer(cfg, out_dir, frozen_navigator=navigator).run()
    return {
        "controller": label(controller),
        "controller_source": controller,
        "seed": seed,
        "policy": str(out_dir / "policy.pt"),
        "iterations": summary["iterations"],
        "frames": summary["frames"],
        "wall_s": round(summary["wall_s"], 1),
        "mean_frames_per_s": round(summary["mean_frames_per_s"], 1),
        "last_train_success_rate": summary["last_train_success_rate"],
    }


def pooled(results: list[CellResult]) -> CellResult:
    """One cell from the cells of several seeds: their records concatenated, rows renumbered so
    that bootstrap intervals still resample whole rows."""
    recs = [r.records for r in results]
    offsets = np.cumsum([0] + [int(r.row.max()) + 1 if len(r) else 0 for r in recs[:-1]])
    records = EpisodeRecords(
        **{
            f.name: np.concatenate(
                [getattr(r, f.name) + (o if f.name == "row" else 0) for r, o in zip(recs, offsets)]
            )
            for f in dataclasses.fields(EpisodeRecords)
        }
    )
    first = results[0]
    return dataclasses.replace(
        first,
        episodes=sum(r.episodes for r in results),
        records=records,
        trajectory=None,
        steps=max(r.steps for r in results),
        wall_s=sum(r.wall_s for r in results),
    )


def _record(study: StudyConfig, result: CellResult, adversaries: str, source: list[str]) -> dict[str, Any]:
    rec = evaluated_record(result, study)
    return {**rec, "adversaries": adversaries, "adversary_policy": source}


def evaluate_cells(
    study: StudyConfig, scenarios: list[EvalScenario], policies: dict[tuple[str, int], str]
) -> list[dict[str, Any]]:
    """Per (scenario, controller): its record under the standard adversaries and under its own
    best-response adversaries (the seeds' cells pooled, each seed's success rate kept)."""
    records = []
    cells = [(sc, c) for sc in scenarios for c in study.controllers]
    for sc, controller in tqdm(cells, desc="evaluation", unit="cell"):
        standard = run_cell(sc, controller, study)
        records.append(_record(study, standard, STANDARD, [study.adversary_policy]))
        paths = [policies[(controller, s)] for s in study.best_response.seeds]
        per_seed = [run_cell(sc, controller, dataclasses.replace(study, adversary_policy=p)) for p in paths]
        rec = _record(study, pooled(per_seed), BEST_RESPONSE, paths)
        rec["per_seed_success_rate"] = [float(np.mean(r.records.outcome == SUCCESS)) for r in per_seed]
        records.append(rec)
    return records


def comparison_rows(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per (controller, paradigm): standard and best-response success with CIs, and the drop."""
    by_key = {(r["controller"], r["scenario"], r["adversaries"]): r for r in records}
    controllers = list(dict.fromkeys(r["controller"] for r in records))
    scenarios = list(dict.fromkeys(r["scenario"] for r in records))
    rows = []
    for controller, scenario in ((c, sc) for c in controllers for sc in scenarios):
        std, br = by_key[(controller, scenario, STANDARD)], by_key[(controller, scenario, BEST_RESPONSE)]
        rows.append(
            {
                "controller": controller,
                "paradigm": scenario,
                "standard_success": std["success_rate"],
                "standard_low": std["success_rate_ci"][0],
                "standard_high": std["success_rate_ci"][1],
                "best_response_success": br["success_rate"],
                "best_response_low": br["success_rate_ci"][0],
                "best_response_high": br["success_rate_ci"][1],
                "drop": std["success_rate"] - br["success_rate"],
                "standard_episodes": std["robot_episodes"],
                "best_response_episodes": br["robot_episodes"],
            }
        )
    return rows


def _pct(value: float) -> str:
    return "-" if value is None or not math.isfinite(value) else f"{100 * value:.0f}%"


def markdown(rows: list[dict[str, Any]], adversary_policy: str) -> str:
    """The best-response table (success rates with 95% Wilson intervals; drop in points)."""
    lines = [
        f"| controller | paradigm | standard success ({label(adversary_policy)})"
        " | best-response success | drop |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        std = f"{_pct(r['standard_success'])} [{_pct(r['standard_low'])}, {_pct(r['standard_high'])}]"
        br = (
            f"{_pct(r['best_response_success'])}"
            f" [{_pct(r['best_response_low'])}, {_pct(r['best_response_high'])}]"
        )
        drop = "-" if not math.isfinite(r["drop"]) else f"{100 * r['drop']:+.0f} pts"
        lines.append(f"| {r['controller']} | {r['paradigm']} | {std} | {br} | {drop} |")
    return "\n".join(lines)


def write_csv(rows: list[dict[str, Any]], path: Path) -> Path:
    """The comparison rows as CSV (one line per controller and paradigm)."""
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    return path


def plot_best_response(rows: list[dict[str, Any]], path: str | Path, title: str = "") -> Path:
    """Grouped bars: per paradigm, each controller's success under the standard and under its
    best-response adversaries, with CI whiskers."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paradigms = list(dict.fromkeys(r["paradigm"] for r in rows))
    controllers = list(dict.fromkeys(r["controller"] for r in rows))
    fig, axes = plt.subplots(
        1, len(paradigms), figsize=(max(8.0, 1.2 + 1.1 * len(controllers) * len(paradigms)), 4.2)
    )
    axes = np.atleast_1d(axes)
    x, width = np.arange(len(controllers)), 0.38
    for ax, paradigm in zip(axes, paradigms):
        sel = {r["controller"]: r for r in rows if r["paradigm"] == paradigm}
        for shift, key, name, color in (
            (-width / 2, "standard", "standard adversaries", "tab:blue"),
            (width / 2, "best_response", "best-response adversaries", "tab:red"),
        ):
            values = np.array([sel[c][f"{key}_success"] for c in controllers], dtype=float)
            low = np.array([sel[c][f"{key}_low"] for c in controllers], dtype=float)
            high = np.array([sel[c][f"{key}_high"] for c in controllers], dtype=float)
            ax.bar(x + shift, values, width, label=name, color=color, alpha=0.8)
            ax.errorbar(
                x + shift, values, yerr=[values - low, high - values], fmt="none", ecolor="k", capsize=3
            )
        ax.set_xticks(x, controllers, rotation=30, ha="right", fontsize=8)
        ax.set_ylim(0, 1)
        ax.set_title(paradigm)
        ax.grid(axis="y", alpha=0.3)
    axes[0].set_ylabel("success rate")
    axes[0].legend(fontsize=8, loc="upper right")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def run_best_response(study: StudyConfig, run_dir: str | Path) -> str:
    """Trains best-response adversaries for every (controller, seed), evaluates both conditions,
    writes the JSON/CSV/Markdown/figure into ``run_dir``; returns the Markdown table."""
    scenarios = preflight(study)
    flat = [sc.name for sc in scenarios if not sc.n_adversaries]
    if flat:
        raise ConfigError(
            f"invalid config value scenarios={study.scenarios!r}: allowed adversarial scenarios only"
            f" (e.g. [chasing, blocking, crossing]); {flat} have no adversaries"
        )
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    br = study.best_response
    runs = [(c, s) for c in study.controllers for s in br.seeds]
    training, policies = [], {}
    bar = tqdm(runs, desc="best responses", unit="run")
    for controller, seed in bar:
        bar.set_postfix_str(f"{label(controller)} seed={seed}")
        info = train_best_response(study, controller, seed, run_dir)
        training.append(info)
        policies[(controller, seed)] = info["policy"]
    records = evaluate_cells(study, scenarios, policies)
    rows = comparison_rows(records)
    cfg = best_response_train_config(study, br.seeds[0])
    meta = {
        "tau": study.tau,
        "adversary_policy": study.adversary_policy,
        "frames_budget": br.frames,
        "frames_per_run": cfg.iterations * cfg.frames_per_iteration,
        "iterations": cfg.iterations,
        "seeds": list(br.seeds),
        "train_overrides": list(br.train_overrides),
        "algo": cfg.algo.name,
        "episodes_per_cell_and_seed": study.episodes,
        "navigator_deterministic": study.navigator_deterministic,
        "adversary_deterministic": study.adversary_deterministic,
    }
    payload = {"meta": meta, "training": training, "rows": rows, "records": records}
    (run_dir / JSON_NAME).write_text(json.dumps(json_safe(payload), indent=2))
    write_csv(rows, run_dir / CSV_NAME)
    table = markdown(rows, study.adversary_policy)
    (run_dir / MD_NAME).write_text(table + "\n")
    budget = f"{meta['frames_per_run']} frames per controller and seed, seeds {meta['seeds']}"
    if study.figures:
        title = f"best-response adversaries ({budget}, tau={study.tau:g})"
        plot_best_response(rows, run_dir / "figures" / FIGURE, title)
    return f"## best response (tau={study.tau:g}, {budget})\n{table}"
