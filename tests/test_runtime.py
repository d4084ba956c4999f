"""The allocator setting (navrl/runtime.py): what it changes in glibc, and who applies it."""

from __future__ import annotations

import os
import platform
import subprocess
import sys
import textwrap

import pytest

import navrl
from navrl.config.schema import ConfigError, EnvConfig, validate_env
from navrl.runtime import tune_allocator

GLIBC = sys.platform.startswith("linux") and platform.libc_ver()[0] == "glibc"

# The collector's loop on a 1024-env game (eager): the minor page faults of 10 steps (after 5 of
# warm-up), in a fresh process, since the setting is process-wide. Whether glibc's *dynamic*
# defaults fault depends on how the heap happens to lie (measured: seeds 0 and 2 ~1000 a step,
# seed 1 none; one CI run saw 5 faults over three seeds), so both processes pin glibc's start-up
# threshold (MALLOC_MMAP_THRESHOLD_ = 128 KiB: every large buffer mapped afresh, no adjustment),
# the worst case of the defaults made certain; the tuned process's mallopt overrides it.
_STEPS = textwrap.dedent(
    """
    import resource, sys, torch, navrl
    env = navrl.make_env(
        "mixed", num_envs=1024, seed=0, tau=1.0, compile=False,
        **{"env.tune_allocator": sys.argv[1] == "tuned"},
    )
    specs = {g: env.full_action_spec[g, "action"] for g in env.group_map}
    torch.manual_seed(0)
    td = env.reset()
    for step in range(15):
        if step == 5:
            before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
        for group, spec in specs.items():
            td[group, "action"] = spec.rand()
        td = env.step_and_maybe_reset(td)[1]
    print(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
    """
)


def _faults(mode: str) -> int:
    env = dict(os.environ, MALLOC_MMAP_THRESHOLD_=str(128 * 1024))
    done = subprocess.run(
        [sys.executable, "-c", _STEPS, mode], capture_output=True, text=True, check=True, env=env
    )
    return int(done.stdout.strip())


@pytest.mark.skipif(not GLIBC, reason="mallopt is glibc's")
def test_tuned_malloc_reuses_freed_step_buffers_instead_of_faulting_them_in_again():
    default, tuned = _faults("default"), _faults("tuned")
    # Measured (session 10): 71,664 faults in the 10 timed steps with the pinned threshold, 2 tuned.
    assert default >= 2000, default
    assert tuned * 20 <= default, (tuned, default)


def test_tune_allocator_reports_where_it_applies_and_is_idempotent():
    assert tune_allocator() is GLIBC
    assert tune_allocator() is GLIBC


@pytest.mark.parametrize("flag", [True, False])
def test_an_env_applies_the_setting_only_when_its_config_asks(monkeypatch, flag):
    calls = []
    monkeypatch.setattr("navrl.game.env.tune_allocator", lambda: calls.append(1) or True)
    navrl.make_env("chasing", num_envs=2, compile=False, **{"env.tune_allocator": flag})
    assert calls == ([1] if flag else [])


def test_a_non_boolean_setting_fails_naming_the_key():
    with pytest.raises(ConfigError, match=r"env.tune_allocator='yes': allowed true or false"):
        validate_env(EnvConfig(tune_allocator="yes"))
