"""The whole evaluation: checks every input first, runs the scenario x controller cells, writes
results, trajectories and figures into a run dir (what ``navrl-eval`` and ``navrl-plot`` call)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf
from tqdm import tqdm

from navrl.config import CONF_DIR
from navrl.config.eval_schema import EvalConfig, validate_eval
from navrl.config.schema import ConfigError
from navrl.evaluation.controllers import check_adversary, check_controller
from navrl.evaluation.plots import META, replot
from navrl.evaluation.report import (
    evaluated_record,
    save_trajectories,
    write_results,
)
from navrl.evaluation.runner import run_cell
from navrl.evaluation.scenarios import EvalScenario, check_placement, load_scenario, with_adversaries


def to_eval_config(cfg: DictConfig | dict) -> EvalConfig:
    """A composed ``conf/eval.yaml`` -> validated EvalConfig."""
    try:  # reading the items and to_object too: they resolve ${...} and find ??? values
        wanted = {k: v for k, v in cfg.items() if k != "hydra"}
        merged = OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(EvalConfig), wanted))
    except Exception as err:  # omegaconf raises several types; all mean "bad key, type or value"
        raise ConfigError(f"invalid config: {err}") from err
    return validate_eval(merged)


def preflight(cfg: EvalConfig) -> list[EvalScenario]:
    """Every check that can fail before any episode runs: scenarios, placements, controllers,
    checkpoints, the adversary policy. Returns the loaded scenarios."""
    scenarios = [load_scenario(name, cfg.env) for name in cfg.scenarios]
    for sc in scenarios:
        check_placement(sc, cfg.env, cfg.tau)
        with_adversaries(sc, cfg.n_adversaries)
        for driver in sc.navigator_drivers:
            if driver != "test":
                check_controller(driver, cfg.env)
    for name in cfg.controllers:
        check_controller(name, cfg.env)
    if any("policy" in sc.adversary_drivers for sc in scenarios):
        check_adversary(cfg.adversary_policy, cfg.env)
    return scenarios


def resolve_reward_logs(logs: dict[str, list[str]]) -> dict[str, Path]:
    """Schedule -> the first existing history file among its candidates (cwd, then project root)."""
    out = {}
    for name, candidates in logs.items():
        for c in candidates:
            hit = next((p for p in (Path(c), CONF_DIR.parent / c) if p.is_file()), None)
            if hit is not None:
                out[name] = hit.resolve()
                break
    return out


def run_evaluation(cfg: EvalConfig, run_dir: str | Path, progress: bool = True) -> list[dict[str, Any]]:
    """Runs every cell, writes results.json/.csv, trajectories.npz, eval_meta.json and figures."""
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    scenarios = preflight(cfg)
    cells = [(sc, c) for sc in scenarios for c in cfg.controllers]
    results, records = [], []
    bar = tqdm(cells, desc="cells", unit="cell", disable=not progress)
    for sc, controller in bar:
        bar.set_postfix_str(f"{sc.name} x {controller}")
        result = run_cell(sc, controller, cfg)
        results.append(result)
        records.append(evaluated_record(result, cfg))
    write_results(records, run_dir)
    save_trajectories(results, run_dir)
    meta = {
        "adversarial": {sc.name: sc.n_adversaries > 0 for sc in scenarios},
        "reward_logs": {k: str(v) for k, v in resolve_reward_logs(cfg.reward_logs).items()},
        "footprint_every": cfg.footprint_every,
        "gif_stride": cfg.gif_stride,
        "gif": cfg.gif,
    }
    (run_dir / META).write_text(json.dumps(meta, indent=2))
    if cfg.figures:
        replot(run_dir)
    return records
