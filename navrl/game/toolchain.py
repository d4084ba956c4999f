"""Whether ``torch.compile`` can build kernels on this machine, probed once per process.

Inductor compiles the env step into C++ (CPU) or Triton (CUDA) kernels at the first step, which
needs a C/C++ compiler and the Python headers. Machines without them (slim containers, fresh
laptops) would otherwise fail at that first step with ``InvalidCxxCompiler`` or ``Python.h: No such
file or directory``; the env steps eagerly there instead (slower, same results).
"""

from __future__ import annotations

import functools
import os
import shutil
import subprocess
import sysconfig
import warnings

import torch

_warned = False


def _works(compiler: str) -> bool:
    path = shutil.which(compiler)
    if path is None:
        return False
    try:
        subprocess.run([path, "--version"], capture_output=True, timeout=30, check=True)
    except (OSError, subprocess.SubprocessError):
        return False
    return True


@functools.cache
def compile_blocker(device_type: str) -> str | None:
    """Why torch.compile cannot build kernels for ``device_type`` here, or None when it can."""
    if device_type == "cpu":
        # Inductor's own search on Linux: $CXX, else g++ (conda's only on request).
        candidates = [os.environ.get("CXX", "g++")]
        what = "C++ compiler"
    elif device_type == "cuda":
        # Triton builds its launcher with $CC, else the first of cc, gcc, clang.
        candidates = [os.environ["CC"]] if "CC" in os.environ else ["cc", "gcc", "clang"]
        what = "C compiler"
    else:
        return None
    if not any(_works(c) for c in candidates):
        hint = "install g++" if device_type == "cpu" else "install gcc"
        return f"no working {what} ({' or '.join(candidates)} not found or failing; {hint})"
    include = sysconfig.get_paths()["include"]
    if not os.path.exists(os.path.join(include, "Python.h")):
        return f"no Python headers ({include}/Python.h missing; install python3-dev)"
    return None


def compile_usable(device: torch.device | str) -> bool:
    """True where torch.compile can build the env step; warns once per process where it cannot."""
    global _warned
    reason = compile_blocker(torch.device(device).type)
    if reason is None:
        return True
    if not _warned:
        _warned = True
        warnings.warn(
            f"env.compile=true but torch.compile cannot build here: {reason}. "
            "Stepping the env eagerly (slower, same results); set env.compile=false to silence this.",
            RuntimeWarning,
            stacklevel=3,
        )
    return False
