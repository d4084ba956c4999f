"""The paper's sensitivity analysis: one aggressiveness or sensor parameter swept at evaluation time.

Each point fixes one parameter for every adversary (``max_speed`` m/s, ``side`` m, ``rho2``
1/m^2 perception precision), or sets ``tau`` (all three jointly, through the env's endpoints),
or corrupts the navigators' LIDAR (``lidar_noise``: range noise std, m; ``beam_dropout``: the
probability that a beam reads "no return"), or sets the crowd's size (``n_adversaries``; learned
adversaries see their nearest trained-with number of fellows), and runs every controller on the
study's scenario with the evaluation runner.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

from tqdm import tqdm

from navrl.config.eval_schema import EvalConfig, validate_eval
from navrl.config.schema import ConfigError
from navrl.config.study_schema import SENSOR, check_sweep
from navrl.evaluation.report import evaluated_record, json_safe
from navrl.evaluation.runner import cell_game_config, run_cell
from navrl.evaluation.scenarios import EvalScenario
from navrl.evaluation.suite import preflight
from navrl.game import NavigationGame
from navrl.sim.layouts import LayoutError


def at_point(cfg: EvalConfig, parameter: str, value: float) -> EvalConfig:
    """``cfg`` with ``parameter`` at ``value``: fixed for every adversary, tau set to it, the
    navigators' LIDAR corrupted by it (m or probability), or that many adversaries per row."""
    if parameter == "tau":
        return dataclasses.replace(cfg, tau=float(value))
    if parameter == "n_adversaries":
        return dataclasses.replace(cfg, n_adversaries=int(value))
    if parameter in SENSOR:
        lidar = dataclasses.replace(cfg.env.lidar, **{SENSOR[parameter]: float(value)})
        return dataclasses.replace(cfg, env=dataclasses.replace(cfg.env, lidar=lidar))
    agg = dataclasses.replace(cfg.env.aggressiveness, **{parameter: [float(value), float(value)]})
    return dataclasses.replace(cfg, env=dataclasses.replace(cfg.env, aggressiveness=agg))


def check_points(cfg: EvalConfig, sweep: dict[str, list[float]], scenarios: list[EvalScenario]) -> None:
    """What can fail at a point, checked before any episode runs: the env config of every point,
    and that every crowd size fits each scenario (its layouts are drawn once, as the cell will)."""
    for parameter, values in sweep.items():
        for value in values:
            point = at_point(cfg, parameter, value)
            try:
                validate_eval(point)
                if parameter != "n_adversaries":
                    continue
                for sc in scenarios:
                    NavigationGame(cell_game_config(sc, point)).reset()
            except (ConfigError, LayoutError) as err:
                raise ConfigError(f"sweep.{parameter}={value:g}: {err}") from err


def run_sensitivity(
    cfg: EvalConfig, sweep: dict[str, list[float]], run_dir: str | Path, progress: bool = True
) -> list[dict[str, Any]]:
    """Runs every (parameter, value, scenario, controller) cell; writes sensitivity.json and one
    figure per parameter into ``run_dir``; returns the records (each with parameter and value)."""
    check_sweep(sweep)
    scenarios = preflight(cfg)
    check_points(cfg, sweep, scenarios)
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    points = [
        (p, v, sc, c) for p, vs in sweep.items() for v in vs for sc in scenarios for c in cfg.controllers
    ]
    records = []
    bar = tqdm(points, desc="points", unit="cell", disable=not progress)
    for parameter, value, sc, controller in bar:
        bar.set_postfix_str(f"{parameter}={value:g} {sc.name} x {controller}")
        point = at_point(cfg, parameter, value)
        result = run_cell(sc, controller, point)
        record = evaluated_record(result, point)
        records.append({"parameter": parameter, "value": float(value), **record})
    (run_dir / "sensitivity.json").write_text(json.dumps(json_safe(records), indent=2))
    if cfg.figures:
        plot_sensitivity(records, run_dir / "figures")
    return records


def plot_sensitivity(records: list[dict[str, Any]], out_dir: str | Path) -> list[Path]:
    """Success rate and extra time against each swept parameter, one curve (with CI band) per
    controller and scenario; one PNG per parameter."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    units = {
        "max_speed": "adversary max speed (m/s)",
        "side": "adversary side (m)",
        "rho2": "rho^2",
        "tau": "tau",
        "lidar_noise": "LIDAR range noise std (m)",
        "beam_dropout": "beam dropout probability",
        "n_adversaries": "adversaries per episode",
    }
    paths = []
    for parameter in dict.fromkeys(r["parameter"] for r in records):
        rows = [r for r in records if r["parameter"] == parameter]
        fig, axes = plt.subplots(1, 2, figsize=(11, 4))
        for key, ax, label in (
            (("success_rate"), axes[0], "success rate"),
            ("extra_time", axes[1], "extra time (s)"),
        ):
            for curve in dict.fromkeys((r["scenario"], r["controller"]) for r in rows):
                pts = sorted(
                    (r for r in rows if (r["scenario"], r["controller"]) == curve), key=lambda r: r["value"]
                )
                xs = [r["value"] for r in pts]
                ys = [r[key] if r[key] is not None else float("nan") for r in pts]
                lo = [r[f"{key}_ci"][0] if r[key] is not None else float("nan") for r in pts]
                hi = [r[f"{key}_ci"][1] if r[key] is not None else float("nan") for r in pts]
                (line,) = ax.plot(xs, ys, marker="o", label=f"{curve[1]} ({curve[0]})")
                ax.fill_between(xs, lo, hi, color=line.get_color(), alpha=0.2)
            ax.set_xlabel(units[parameter])
            ax.set_ylabel(label)
            if parameter == "rho2":
                ax.set_xscale("log")
            ax.grid(alpha=0.3)
        axes[0].set_ylim(0, 1)
        axes[0].legend(fontsize=8)
        fig.suptitle(f"sensitivity to {parameter}")
        fig.tight_layout()
        path = out_dir / f"sensitivity_{parameter}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)
    return paths
