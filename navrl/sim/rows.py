"""Kernels compiled once for any row count: resets place and observe a few rows of a batch at a
time, a different count at almost every step.

``torch.compile(dynamic=True)`` traces one kernel for every count but specialises a count of 1 (a
second compilation, seconds, the first time a lone row resets: often inside a timed or training
window). :func:`for_any_rows` runs a lone row beside a copy of itself instead and drops the copy's
outputs, so each kernel is compiled once per process.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

import torch
from torch.utils._pytree import tree_map


def _pair(x: Any) -> Any:
    return torch.cat((x, x)) if isinstance(x, torch.Tensor) else x  # contiguous, as the rows are


def _first(x: Any) -> Any:
    return x[:1] if isinstance(x, torch.Tensor) else x


@functools.cache
def for_any_rows(fn: Callable[..., Any]) -> Callable[..., Any]:
    """``fn(rows, *args)`` compiled for any row count (cached per ``fn``): ``rows`` is a tuple whose
    tensors (nested tuples and dicts allowed) all lead with the row dim R; ``args`` are the rest.
    Outputs lead with the row dim too (tensors, or tuples / dicts of them)."""
    kernel = torch.compile(fn, dynamic=True)

    def call(rows: tuple, *args: Any) -> Any:
        leaves = [x for x in torch.utils._pytree.tree_leaves(rows) if isinstance(x, torch.Tensor)]
        if leaves and leaves[0].shape[0] == 1:
            return tree_map(_first, kernel(tree_map(_pair, rows), *args))
        return kernel(rows, *args)

    return call
