"""Results on disk: one record per cell (results.json / results.csv), trajectories (.npz), and the
Markdown table printed at the end of ``navrl-eval``."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from navrl.evaluation.metrics import METRICS, summarize

if TYPE_CHECKING:
    from navrl.config.eval_schema import EvalConfig
    from navrl.evaluation.runner import CellResult


def label(name: str) -> str:
    """Short name of a controller for tables and plots (a policy path gives its file stem)."""
    return Path(name).stem if name.endswith(".pt") else name


RESULTS_JSON, RESULTS_CSV, TRAJECTORIES = "results.json", "results.csv", "trajectories.npz"
TABLE_COLUMNS = (
    ("success_rate", "success", "{:.1%}"),
    ("collision_rate", "collision", "{:.1%}"),
    ("timeout_rate", "timeout", "{:.1%}"),
    ("extra_time", "extra time (s)", "{:.2f}"),
    ("extra_distance", "extra dist. (m)", "{:.2f}"),
    ("average_speed", "avg speed (m/s)", "{:.2f}"),
    ("min_separation", "min sep. (m)", "{:.2f}"),
)


def cell_record(
    result: CellResult, goal_radius: float, v_ref: float, level: float, samples: int, seed: int
) -> dict[str, Any]:
    """The results.json record of a cell: names, counts, every metric and its ``<name>_ci``."""
    record: dict[str, Any] = {
        "scenario": result.scenario,
        "controller": label(result.controller),
        "controller_source": result.controller,
        "episodes": result.episodes,
    }
    record |= summarize(result.records, goal_radius, v_ref, level, samples, seed)
    record |= {"sim_steps": result.steps, "wall_s": round(result.wall_s, 3)}
    return record


def evaluated_record(result: CellResult, cfg: EvalConfig) -> dict[str, Any]:
    """:func:`cell_record` with the measuring settings (goal radius, v_ref, CI level, bootstrap
    samples, seed) of the evaluation config ``cfg``."""
    return cell_record(
        result, cfg.env.rewards.goal_radius, cfg.v_ref, cfg.ci_level, cfg.bootstrap_samples, cfg.seed
    )


def json_safe(value: Any) -> Any:
    """``value`` with every non-finite float (nested in dicts, lists, tuples) as None: valid JSON."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    return value


def write_results(records: list[dict[str, Any]], run_dir: str | Path) -> tuple[Path, Path]:
    """Writes results.json (a list of records; NaN as null) and results.csv (CIs as _low/_high)."""
    run_dir = Path(run_dir)
    js = run_dir / RESULTS_JSON
    js.write_text(json.dumps(json_safe(records), indent=2))
    flat = []
    for r in records:
        row = {}
        for key, value in r.items():
            if key.endswith("_ci"):
                row[f"{key[:-3]}_low"], row[f"{key[:-3]}_high"] = value
            else:
                row[key] = value
        flat.append(row)
    path = run_dir / RESULTS_CSV
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(flat[0]) if flat else [])
        writer.writeheader()
        writer.writerows(flat)
    return js, path


def read_results(run_dir: str | Path) -> list[dict[str, Any]]:
    """results.json of a run dir, nulls back to NaN."""
    records = json.loads((Path(run_dir) / RESULTS_JSON).read_text())
    for r in records:
        for key in METRICS:
            if r.get(key) is None:
                r[key] = math.nan
            ci = r.get(f"{key}_ci")
            if ci is not None:
                r[f"{key}_ci"] = [math.nan if v is None else v for v in ci]
    return records


def _fmt(value: float | None, fmt: str) -> str:
    return "-" if value is None or not math.isfinite(value) else fmt.format(value)


def markdown_table(records: list[dict[str, Any]]) -> str:
    """One row per cell: every metric with its CI in brackets."""
    head = ["scenario", "controller", "episodes", *(title for _, title, _ in TABLE_COLUMNS)]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in records:
        cells = [r["scenario"], r["controller"], str(r["episodes"])]
        for key, _, fmt in TABLE_COLUMNS:
            low, high = r.get(f"{key}_ci", [None, None])
            cells.append(f"{_fmt(r.get(key), fmt)} [{_fmt(low, fmt)}, {_fmt(high, fmt)}]")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def save_trajectories(results: list[CellResult], run_dir: str | Path) -> Path | None:
    """Saves each cell's kept poses as ``<scenario>|<controller>|<field>`` arrays in one .npz."""
    arrays = {
        f"{r.scenario}|{label(r.controller)}|{key}": value
        for r in results
        if r.trajectory is not None
        for key, value in r.trajectory.items()
    }
    if not arrays:
        return None
    path = Path(run_dir) / TRAJECTORIES
    np.savez_compressed(path, **arrays)
    return path


def load_trajectories(run_dir: str | Path) -> dict[tuple[str, str], dict[str, np.ndarray]]:
    """(scenario, controller) -> the trajectory dict saved by :func:`save_trajectories` ({} if none)."""
    path = Path(run_dir) / TRAJECTORIES
    if not path.is_file():
        return {}
    out: dict[tuple[str, str], dict[str, np.ndarray]] = {}
    with np.load(path) as data:
        for key in data.files:
            scenario, controller, name = key.split("|")
            out.setdefault((scenario, controller), {})[name] = data[key]
    return out
