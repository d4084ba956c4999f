"""Output heads shared by both groups: a Gaussian with state-independent log-std, a value head."""

from __future__ import annotations

import torch
from torch import Tensor, nn


class GaussianHead(nn.Module):
    """features [*B, H] -> (loc [*B, D], scale [*B, D]); loc pre-tanh, scale = exp(log_std) expanded."""

    def __init__(self, in_features: int, action_dim: int, init_log_std: float = 0.0) -> None:
        super().__init__()
        self.loc = nn.Linear(in_features, action_dim)
        self.log_std = nn.Parameter(torch.full((action_dim,), float(init_log_std)))

    def forward(self, features: Tensor) -> tuple[Tensor, Tensor]:
        loc = self.loc(features)
        return loc, self.log_std.exp().expand_as(loc)


class ValueHead(nn.Module):
    """features [*B, H] -> state value [*B, 1] (return units)."""

    def __init__(self, in_features: int) -> None:
        super().__init__()
        self.value = nn.Linear(in_features, 1)

    def forward(self, features: Tensor) -> Tensor:
        return self.value(features)
