"""Path-following curricula: tau as a function of training progress (paper Sec. III-A, Alg. 1).

``progress`` is counted in the schedule's unit (training iterations or collected frames) and E is
the schedule's horizon in that unit. Every schedule maps [0, inf) into [0, 1]; none imports navrl.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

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


@dataclass
class PathClock:
    """The adaptive path-following clock: the progress a schedule reads, advanced only while the
    protagonist keeps up.

    A path-following method stays near its path instead of running ahead of it: the schedule's
    tau(progress) is the path, and this clock stops whenever the protagonist's smoothed training
    success falls below ``min_success``, so tau waits at a level the protagonist still holds and
    moves on once it holds it again. ``min_success`` 0 is the fixed schedule (the clock always runs).
    ``smoothing`` is the weight of the past in the success's exponential moving average.
    ``min_pace`` is the share of each step the clock still adds while the protagonist is behind: a
    deadline, so the path ends by horizon / min_pace at the latest even where training success never
    reaches the threshold (0: the clock waits as long as it takes; 1: the fixed schedule).
    """

    min_success: float = 0.0
    smoothing: float = 0.9
    min_pace: float = 0.0
    progress: float = 0.0
    success: float | None = field(default=None)  # the smoothed success; None before any episode

    def __post_init__(self) -> None:
        if not 0.0 <= self.min_success <= 1.0:
            raise ValueError(f"invalid schedule min_success={self.min_success!r}: allowed [0, 1]")
        if not 0.0 <= self.smoothing < 1.0:
            raise ValueError(f"invalid schedule smoothing={self.smoothing!r}: allowed [0, 1)")
        if not 0.0 <= self.min_pace <= 1.0:
            raise ValueError(f"invalid schedule min_pace={self.min_pace!r}: allowed [0, 1]")

    def advance(self, step: float, success: float | None) -> float:
        """Folds this iteration's success rate (None: no episode ended) into the average, then adds
        ``step`` (iterations or frames) when the average is >= min_success, else ``min_pace * step``;
        returns the progress."""
        if success is not None and math.isfinite(success):
            prev = self.success
            self.success = success if prev is None else self.smoothing * prev + (1 - self.smoothing) * success
        if self.min_success <= 0 or (self.success is not None and self.success >= self.min_success):
            self.progress += float(step)
        else:
            self.progress += self.min_pace * float(step)
        return self.progress

    def state_dict(self) -> dict[str, float | None]:
        """What a checkpoint keeps: {"progress", "success"}."""
        return {"progress": self.progress, "success": self.success}

    def load_state_dict(self, state: dict[str, float | None]) -> None:
        """Restores :meth:`state_dict`'s output."""
        self.progress = float(state["progress"])
        self.success = None if state["success"] is None else float(state["success"])
