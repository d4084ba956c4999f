"""Aggressiveness: one parameter tau in [0, 1] indexes the adversaries' capabilities (paper Sec. III-A)."""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor

from navrl.config.schema import AggressivenessConfig


@dataclass(frozen=True)
class Capabilities:
    """Adversary capabilities per env row: max speed (m/s), square side (m), rho^2 (1/m^2)."""

    max_speed: Tensor
    side: Tensor
    rho2: Tensor

    @property
    def noise_std(self) -> Tensor:
        """Standard deviation (m) of the additive position noise N(0, 1/rho^2 I)."""
        return self.rho2.rsqrt()


def aggressiveness(tau: Tensor, cfg: AggressivenessConfig, check: bool = True) -> Capabilities:
    """Linear maps tau ``[*B]`` -> capabilities ``[*B]`` between the configured endpoints.

    ``check=False`` skips the range check (a host sync) where tau was validated on entry.
    """
    if check and torch.any((tau < 0) | (tau > 1)):
        raise ValueError(f"tau must lie in [0, 1], got min {tau.min():.3g}, max {tau.max():.3g}")

    def lerp(pair: list[float]) -> Tensor:
        return pair[0] + (pair[1] - pair[0]) * tau

    return Capabilities(lerp(cfg.max_speed), lerp(cfg.side), lerp(cfg.rho2))
