"""``navrl-eval``: every scenario x controller cell, batched; results, a Markdown table, figures.

navrl-eval controllers=[navrl_discrete,orca,cadrl,drlmaca,straight] \\
    scenarios=[swap6,chasing,blocking,crossing] episodes=200
"""

from __future__ import annotations

import sys

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

import navrl.config.eval_schema  # noqa: F401  (registers eval_schema in Hydra's ConfigStore)
from navrl.config import CONF_DIR
from navrl.config.schema import ConfigError
from navrl.sim.layouts import LayoutError
from navrl.training.checkpoint import CheckpointError


@hydra.main(config_path=str(CONF_DIR), config_name="eval", version_base=None)
def main(cfg: DictConfig) -> float:
    """Validates everything, runs the cells, prints the table; returns the mean success rate."""
    from navrl.evaluation import run_evaluation, to_eval_config
    from navrl.evaluation.report import markdown_table

    run_dir = HydraConfig.get().runtime.output_dir
    try:
        records = run_evaluation(to_eval_config(cfg), run_dir)
    except (ConfigError, CheckpointError, LayoutError) as err:
        print(f"navrl-eval: {err}", file=sys.stderr)
        sys.exit(2)
    print("\n" + markdown_table(records))
    print(f"\nresults, trajectories and figures in {run_dir}")
    return sum(r["success_rate"] for r in records) / len(records)


if __name__ == "__main__":
    main()
