"""``navrl-study``: robustness studies: ``navrl-study sensitivity|ablation|best_response key=value ...``."""

from __future__ import annotations

import sys

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

import navrl.config.study_schema  # noqa: F401  (registers study_schema in Hydra's ConfigStore)
from navrl.config import CONF_DIR
from navrl.config.schema import ConfigError
from navrl.sim.layouts import LayoutError
from navrl.training.checkpoint import CheckpointError


def _rewrite_argv(argv: list[str]) -> list[str]:
    """``sensitivity`` -> ``kind=sensitivity``; ``scenario=X`` -> ``scenarios=[X]``."""
    out = [argv[0]]
    for i, arg in enumerate(argv[1:]):
        if i == 0 and "=" not in arg and not arg.startswith("-"):
            arg = f"kind={arg}"
        elif arg.startswith("scenario="):
            arg = f"scenarios=[{arg.split('=', 1)[1]}]"
        out.append(arg)
    return out


@hydra.main(config_path=str(CONF_DIR), config_name="study", version_base=None)
def _main(cfg: DictConfig) -> None:
    from navrl.config.study_schema import StudyConfig, validate_study
    from navrl.studies import run_study

    run_dir = HydraConfig.get().runtime.output_dir
    try:
        merged = OmegaConf.merge(
            OmegaConf.structured(StudyConfig), {k: v for k, v in cfg.items() if k != "hydra"}
        )
        study = validate_study(OmegaConf.to_object(merged))
        summary = run_study(study, run_dir)
    except (ConfigError, CheckpointError, LayoutError) as err:
        print(f"navrl-study: {err}", file=sys.stderr)
        sys.exit(2)
    print(f"\n{summary}\n\nresults and figures in {run_dir}")


def main() -> None:
    """Console entry point."""
    sys.argv = _rewrite_argv(sys.argv)
    _main()


if __name__ == "__main__":
    main()
