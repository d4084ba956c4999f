"""Metrics of a cell from its episode records, with 95% confidence intervals.

Rates (success, collision, timeout, aborted) are over all scored robot-episodes, with Wilson score
intervals. Over successful robot-episodes only: extra time = travel time - lower bound, the lower
bound being the straight-line distance to the goal disc, ``max(d - goal_radius, 0)``, driven at
``v_ref`` (m/s); extra distance = path length - ``max(d - goal_radius, 0)``; average speed = path
length / travel time. Min separation is averaged over every robot-episode. Means get percentile
bootstrap intervals that resample whole rows (robots of one row are not independent), from a
seeded generator. See docs/evaluation.md.
"""

from __future__ import annotations

import math
from statistics import NormalDist
from typing import TYPE_CHECKING, Any

import numpy as np

from navrl.game.outcomes import ABORTED, COLLISION, SUCCESS, TIMEOUT

if TYPE_CHECKING:
    from navrl.game.outcomes import EpisodeRecords

RATES = ("success_rate", "collision_rate", "timeout_rate", "aborted_rate")
MEANS = ("extra_time", "extra_distance", "average_speed", "min_separation")
METRICS = RATES + MEANS


def wilson_interval(successes: int, n: int, level: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (low, high); (nan, nan) when n = 0."""
    if n == 0:
        return math.nan, math.nan
    z = NormalDist().inv_cdf(0.5 + level / 2)
    p = successes / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z / denom * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return max(0.0, centre - half), min(1.0, centre + half)


def bootstrap_mean_interval(
    values: np.ndarray,
    mask: np.ndarray,
    groups: np.ndarray,
    level: float = 0.95,
    samples: int = 2000,
    seed: int = 0,
) -> tuple[float, float]:
    """Percentile bootstrap interval of the mean of ``values[mask]`` resampling whole groups.

    values, mask, groups ``[R]``: groups (e.g. env rows) are drawn with replacement, each bringing
    all its records. (nan, nan) when no record is selected.
    """
    if not mask.any():
        return math.nan, math.nan
    ids, inverse = np.unique(groups, return_inverse=True)
    g = ids.shape[0]
    sums = np.bincount(inverse, weights=np.where(mask, values, 0.0), minlength=g)
    counts = np.bincount(inverse, weights=mask.astype(np.float64), minlength=g)
    rng = np.random.default_rng(seed)
    draw = rng.integers(0, g, size=(samples, g))
    total, n = sums[draw].sum(-1), counts[draw].sum(-1)
    means = total[n > 0] / n[n > 0]
    if means.size == 0:
        return math.nan, math.nan
    alpha = (1 - level) / 2
    low, high = np.quantile(means, [alpha, 1 - alpha])
    return float(low), float(high)


def per_episode(records: EpisodeRecords, goal_radius: float, v_ref: float) -> dict[str, np.ndarray]:
    """Per-record extra time (s), extra distance (m), average speed (m/s) ``[R]`` (any outcome)."""
    bound = np.maximum(records.straight_distance - goal_radius, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        speed = np.where(records.travel_time > 0, records.path_length / records.travel_time, 0.0)
    return {
        "extra_time": records.travel_time - bound / v_ref,
        "extra_distance": records.path_length - bound,
        "average_speed": speed,
        "min_separation": records.min_separation,
    }


def summarize(
    records: EpisodeRecords,
    goal_radius: float,
    v_ref: float = 1.0,
    level: float = 0.95,
    bootstrap_samples: int = 2000,
    seed: int = 0,
) -> dict[str, Any]:
    """Every metric of METRICS and its ``<name>_ci`` [low, high], plus counts (see module doc)."""
    n = len(records)
    out: dict[str, Any] = {"robot_episodes": n}
    for name, code in zip(RATES, (SUCCESS, COLLISION, TIMEOUT, ABORTED)):
        hits = int((records.outcome == code).sum())
        out[name] = hits / n if n else math.nan
        out[f"{name}_ci"] = list(wilson_interval(hits, n, level))
    success = records.outcome == SUCCESS
    values = per_episode(records, goal_radius, v_ref)
    everyone = np.ones(n, dtype=bool)
    for name in MEANS:
        mask = everyone if name == "min_separation" else success
        v = values[name]
        out[name] = float(v[mask].mean()) if mask.any() else math.nan
        out[f"{name}_ci"] = list(
            bootstrap_mean_interval(v, mask, records.row, level, bootstrap_samples, seed)
        )
    out["successes"] = int(success.sum())
    return out
