"""Kernels compiled once for any row count (navrl/sim/rows.py)."""

from __future__ import annotations

import pytest
import torch
from torch._dynamo.utils import counters

from navrl.game.toolchain import compile_usable
from navrl.sim.rows import for_any_rows

pytestmark = pytest.mark.skipif(not compile_usable("cpu"), reason="torch.compile cannot build here")


def _scaled_sum(rows, scale):
    x, extra = rows
    return {"out": x * scale + extra["y"][:, None], "rows": x.shape[0]}


def test_every_row_count_uses_one_compiled_kernel_and_matches_eager():
    torch._dynamo.reset()
    counters.clear()
    kernel = for_any_rows(_scaled_sum)
    for rows in (5, 3, 1, 2, 1, 7):
        x, y = torch.randn(rows, 4), torch.randn(rows)
        got = kernel((x, {"y": y}), 2.5)
        want = _scaled_sum((x, {"y": y}), 2.5)
        assert got["out"].shape == (rows, 4)
        torch.testing.assert_close(got["out"], want["out"])
    # One shape-generic trace; a lone row runs as two rows (else a second, size-1 specialisation).
    assert counters["stats"]["unique_graphs"] == 1
    assert for_any_rows(_scaled_sum) is kernel  # cached per function
