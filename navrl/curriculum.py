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


# How the adaptive clock decides that the protagonist keeps up: the level of its success, or its
# learning progress (see PathClock).
CLOCK_GATES = ("level", "progress")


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

    ``gate`` "progress" reads learning progress instead of the level of success: the clock runs
    while the protagonist has settled at the current tau (its fast average, ``smoothing``, within
    ``max_progress`` of a slow one, ``slow_smoothing``) and holds while success is still rising or
    falling there, so tau moves on once training stops improving, wherever the game's own ceiling
    sits. ``min_success`` is then a floor (0: none): the clock also holds while the fast average is
    below it, so a protagonist stuck at zero success is not taken for one that has settled.
    ``min_pace`` is its deadline too.
    """

    min_success: float = 0.0
    smoothing: float = 0.9
    min_pace: float = 0.0
    gate: str = "level"
    slow_smoothing: float = 0.98
    max_progress: float = 0.05
    progress: float = 0.0
    success: float | None = field(default=None)  # the smoothed success; None before any episode
    slow_success: float | None = field(default=None)  # the slow average (gate "progress")

    def __post_init__(self) -> None:
        if not 0.0 <= self.min_success <= 1.0:
            raise ValueError(f"invalid schedule min_success={self.min_success!r}: allowed [0, 1]")
        if not 0.0 <= self.smoothing < 1.0:
            raise ValueError(f"invalid schedule smoothing={self.smoothing!r}: allowed [0, 1)")
        if not 0.0 <= self.min_pace <= 1.0:
            raise ValueError(f"invalid schedule min_pace={self.min_pace!r}: allowed [0, 1]")
        if self.gate not in CLOCK_GATES:
            raise ValueError(f"invalid schedule gate={self.gate!r}: allowed one of {list(CLOCK_GATES)}")
        if self.gate == "progress" and not self.smoothing < self.slow_smoothing < 1.0:
            raise ValueError(
                f"invalid schedule slow_smoothing={self.slow_smoothing!r}: allowed (smoothing, 1)"
            )
        if not 0.0 <= self.max_progress <= 1.0:
            raise ValueError(f"invalid schedule max_progress={self.max_progress!r}: allowed [0, 1]")

    def advance(self, step: float, success: float | None) -> float:
        """Folds this iteration's success rate (None: no episode ended) into the average, then adds
        ``step`` (iterations or frames) when the gate says the protagonist keeps up (see the class
        docstring), else ``min_pace * step``;
        returns the progress."""
        if success is not None and math.isfinite(success):
            self.success = _average(self.success, success, self.smoothing)
            self.slow_success = _average(self.slow_success, success, self.slow_smoothing)
        if self._keeps_up():
            self.progress += float(step)
        else:
            self.progress += self.min_pace * float(step)
        return self.progress

    def _keeps_up(self) -> bool:
        """Whether the clock runs this step (see the class docstring)."""
        if self.gate == "progress":
            if self.success is None or self.slow_success is None:
                return False
            settled = abs(self.success - self.slow_success) <= self.max_progress
            return settled and self.success >= self.min_success
        return self.min_success <= 0 or (self.success is not None and self.success >= self.min_success)

    def state_dict(self) -> dict[str, float | None]:
        """What a checkpoint keeps: {"progress", "success", "slow_success"}."""
        return {"progress": self.progress, "success": self.success, "slow_success": self.slow_success}

    def load_state_dict(self, state: dict[str, float | None]) -> None:
        """Restores :meth:`state_dict`'s output (checkpoints from before the progress gate carry no
        slow average: it starts again from the next success)."""
        self.progress = float(state["progress"])
        self.success = None if state["success"] is None else float(state["success"])
        slow = state.get("slow_success")
        self.slow_success = None if slow is None else float(slow)


def _average(previous: float | None, value: float, smoothing: float) -> float:
    """Exponential moving average with weight ``smoothing`` on the past (the first value as is)."""
    return value if previous is None else smoothing * previous + (1 - smoothing) * value
