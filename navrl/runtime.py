"""Process settings that keep batched torch steps fast on CPU; imports nothing of navrl.

glibc's malloc serves each buffer above its mmap threshold (128 KiB at first, rising with what is
freed) with a fresh ``mmap`` and gives the top of its heap back to the OS once more than the trim
threshold lies free there. A batched step allocates and frees buffers of a few MB every call (a
1024-env LIDAR stack is 4.4 MB), so, depending on how the heap happens to lie, every step can
fault its buffers in again page by page. Measured with benchmarks/sim_throughput.py (mixed game,
1024 envs, compiled, quiet machine, fresh processes): the fused step kernel took 3.0, 7.8 or
10.2 ms in three processes of one config, the whole step 12-14 ms; with the settings below 3.0-3.3
ms and 9-10 ms in every process. Buffers of 32 MiB and more (glibc's largest mmap threshold; a
4096-env swap's scan temporaries are 35 MB) fault in at every step whatever the threshold, so
mapping is switched off: the swap at 4096 envs then stepped in 168 instead of 261 ms eager and 140
instead of 546 ms compiled (same quiet window, one process each), the mixed game at 1024 envs
unchanged.
"""

from __future__ import annotations

import ctypes
import platform
import sys

# mallopt(3) parameters (malloc.h).
_M_TRIM_THRESHOLD, _M_TOP_PAD, _M_MMAP_THRESHOLD, _M_MMAP_MAX = -1, -2, -3, -4
# Buffers below this come from the heap: glibc's largest allowed value on 64-bit (HEAP_MAX / 2).
MMAP_THRESHOLD_BYTES = 32 * 2**20
# Free heap top kept instead of returned to the OS (mallopt takes an int: the largest one).
TRIM_THRESHOLD_BYTES = 2**31 - 1
# Extra heap asked of the OS at each growth, so that a growing batch grows the heap rarely.
TOP_PAD_BYTES = 64 * 2**20
# How many buffers malloc may serve with their own mapping: none, so large ones are reused too.
MMAP_MAX = 0

_tuned: bool | None = None


def tune_allocator() -> bool:
    """Serves every glibc malloc buffer from the heap (no per-buffer mappings; mmap threshold 32 MiB
    where mapping is allowed again) and keeps freed heap (trim at 2 GiB, 64 MiB pad), so that
    step-sized buffers are reused, not mapped and faulted in again at every step.

    Returns True where applied (Linux with glibc), False elsewhere (macOS, Windows, musl: nothing
    changes). Idempotent. The cost: a process keeps the heap it has peaked at (up to 2 GiB free at
    its top) instead of returning it; peak RSS of `benchmarks/train_throughput.py` 1.30-1.36 GB
    with the mappings allowed, 1.40-1.46 GB without.
    """
    global _tuned
    if _tuned is None:
        _tuned = False
        if sys.platform.startswith("linux") and platform.libc_ver()[0] == "glibc":
            libc = ctypes.CDLL(None)
            settings = (
                (_M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES),
                (_M_TRIM_THRESHOLD, TRIM_THRESHOLD_BYTES),
                (_M_TOP_PAD, TOP_PAD_BYTES),
                (_M_MMAP_MAX, MMAP_MAX),
            )
            _tuned = all(libc.mallopt(param, value) == 1 for param, value in settings)
    return _tuned
