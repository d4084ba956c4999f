"""Bad overrides of navrl-eval / navrl-train fail at start-up with one line naming the key and its
allowed range, no traceback (benchmarks/fuzz_inputs.py runs 10k; a sample runs here)."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from omegaconf import OmegaConf

from benchmarks.fuzz_inputs import compose_fast, override_inputs, run_overrides
from navrl.config import load, to_train_config
from navrl.config.schema import ConfigError
from navrl.evaluation import to_eval_config

ROOT = Path(__file__).resolve().parents[2]


def test_fuzzed_overrides_never_crash():
    result = run_overrides(200, seed=1)
    assert result["crash"] == 0, result["crash_examples"]
    assert result["error"] > 100 and result["ok"] > 5


def test_fast_composition_equals_hydra_compose():
    # The fuzzer applies overrides with Hydra's own parser onto the composed file; check it against
    # a full compose on a few inputs that Hydra accepts.
    cache: dict = {}
    compared = 0
    for _, file, overrides in override_inputs(60, seed=2):
        try:
            full = load(file, overrides)
        except Exception:
            continue
        fast = OmegaConf.to_container(compose_fast(file, overrides, cache), resolve=False)
        # Unresolved: an override may be an interpolation that only fails once resolved.
        full_d = {k: v for k, v in OmegaConf.to_container(full, resolve=False).items() if k != "hydra"}
        # Compared as JSON text: a fuzzed nan value is equal to itself there (nan != nan in Python).
        assert json.dumps(fast, sort_keys=True, default=str) == json.dumps(
            full_d, sort_keys=True, default=str
        ), overrides
        compared += 1
    assert compared > 10


@pytest.mark.parametrize(
    ("file", "override", "key"),
    [
        # Before: InterpolationKeyError / MissingMandatoryValue escaped the typed conversion.
        ("train.yaml", "collector.kind=${oops}", "oops"),
        ("train.yaml", "resume=???", "resume"),
        ("eval.yaml", "seed=${nowhere}", "nowhere"),
        # Before: TypeError (unhashable list) in the duplicates check.
        ("eval.yaml", "scenarios=[[1,2]]", "scenarios[0]"),
        ("eval.yaml", "controllers=[[1,2]]", "controllers[0]"),
    ],
)
def test_bad_overrides_give_config_errors(file, override, key):
    typed = to_eval_config if file == "eval.yaml" else to_train_config
    with pytest.raises(ConfigError, match=key.replace("[", r"\[").replace("]", r"\]")):
        typed(load(file, [override]))


def _cli(tool: str, *overrides: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "WANDB_MODE": "offline"}
    code = f"import sys; from navrl.cli.{tool} import main; sys.argv[0] = 'navrl-{tool}'; main()"
    return subprocess.run(
        [sys.executable, "-c", code, *overrides, "hydra.run.dir=${oc.env:TMPDIR,/tmp}/navrl_fuzz_cli"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env=env,
        timeout=300,
    )


@pytest.mark.parametrize(
    ("tool", "override", "message"),
    [
        ("eval", "episodes=-1", r"navrl-eval: invalid config value episodes=-1: allowed an integer >= 1"),
        ("eval", "tau=nan", r"navrl-eval: invalid config value tau=nan: allowed \[0, 1\]"),
        ("train", "algo.lr=-1", r"navrl-train: invalid config value algo.lr=-1.0: allowed \(0, inf\)"),
    ],
)
def test_cli_rejects_bad_values_in_one_line(tool, override, message):
    out = _cli(tool, override)
    assert out.returncode != 0
    assert "Traceback" not in out.stderr
    lines = [line for line in out.stderr.splitlines() if line.strip() and "Warning" not in line]
    assert any(re.search(message, line) for line in lines), out.stderr[-2000:]
