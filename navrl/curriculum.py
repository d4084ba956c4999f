"""Path-following curricula: tau as a function of training progress (paper Sec. III-A, Alg. 1).

``progress`` is counted in the schedule's unit (training iterations or collected frames) and E is
the schedule's horizon in that unit. Every schedule maps [0, inf) into [0, 1]; none imports navrl.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

SCHEDULES = ("discrete", "sigmoid", "linear", "constant", "ladder")


@dataclass(frozen=True)
class Schedule:
    """tau(progress) for one rule.

    discrete: 0, 0.5, 1 in three equal phases of E (the paper's three values).
    sigmoid: 1 / (1 + exp(-(i - center) / temperature)), centre E/2 unless given; temperature 1 is
        the paper's literal formula, the authors' code used i/5 - 30 (temperature 5, centre 150).
    linear: i / E, capped at 1 (the authors' code: E = 300 episodes).
    constant: ``value`` throughout (tau = 1 from the start is the no-curriculum ablation).
    ladder: ``levels`` equal steps from 0 to 1, each lasting E / levels (the authors' code: 4
        levels 100 episodes apart, i.e. E = 400).
    """

    name: str
    horizon: float
    temperature: float = 1.0
    center: float | None = None
    value: float = 1.0
    levels: int = 4

    def __post_init__(self) -> None:
        if self.name not in SCHEDULES:
            raise ValueError(f"invalid schedule name={self.name!r}: allowed one of {list(SCHEDULES)}")
        if not (self.horizon > 0 and math.isfinite(self.horizon)):
            raise ValueError(f"invalid schedule horizon={self.horizon!r}: allowed (0, inf)")
        if self.temperature <= 0:
            raise ValueError(f"invalid schedule temperature={self.temperature!r}: allowed (0, inf)")
        if not 0.0 <= self.value <= 1.0:
            raise ValueError(f"invalid schedule value={self.value!r}: allowed [0, 1]")
        if self.levels < 2:
            raise ValueError(f"invalid schedule levels={self.levels!r}: allowed an integer >= 2")

    def __call__(self, progress: float) -> float:
        """tau in [0, 1] after ``progress`` units of training (iterations or frames)."""
        i, e = max(float(progress), 0.0), self.horizon
        if self.name == "constant":
            return self.value
        if self.name == "linear":
            return min(i / e, 1.0)
        if self.name == "discrete":
            return (0.0, 0.5, 1.0)[min(int(3 * i / e), 2)]
        if self.name == "ladder":
            step = min(int(self.levels * i / e), self.levels - 1)
            return step / (self.levels - 1)
        center = e / 2 if self.center is None else self.center
        z = (i - center) / self.temperature
        return 1.0 / (1.0 + math.exp(-z)) if z > -700 else 0.0
