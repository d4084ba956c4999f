"""Records and metrics against hand-built trajectories with hand-computed values."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from navrl.evaluation.metrics import bootstrap_mean_interval, per_episode, summarize, wilson_interval
from navrl.game.outcomes import ABORTED, COLLISION, SUCCESS, TIMEOUT, EpisodeTracker, separation

F = torch.float32


def approx(value):
    """Float32 trajectories: compare to 1e-5."""
    return pytest.approx(value, abs=1e-5)


def test_wilson_interval_matches_published_values():
    # 8/10 at 95%: the textbook Wilson interval (Newcombe 1998, method 3) is [0.4902, 0.9433].
    low, high = wilson_interval(8, 10)
    assert low == pytest.approx(0.4902, abs=1e-4) and high == pytest.approx(0.9433, abs=1e-4)
    # 0/10: [0, z^2 / (n + z^2)] = [0, 0.2775].
    assert wilson_interval(0, 10) == pytest.approx((0.0, 1.96**2 / (10 + 1.96**2)), abs=1e-4)
    assert all(math.isnan(v) for v in wilson_interval(0, 0))


def _four_rows():
    """Four rows, one navigator (agent 0) and one other agent (agent 1), dt = 5 s, half sizes 0.1 m.

    Row 0 drives (0,0) -> (3,4) -> (3,8) and arrives at step 2 (goal (3, 8.4));
    row 1 moves to (1,0), collides at step 1, then keeps moving (ignored);
    row 2 stands still until truncated at step 2 (timeout);
    row 3 ends at step 1 with no event of its own (aborted).
    """
    pose0 = torch.tensor(
        [
            [[0, 0, 0], [0, 3, 0]],
            [[0, 0, 0], [1.15, 0, 0]],
            [[0, 0, 0], [5, 5, 0]],
            [[0, 0, 0], [0, -1, 0]],
        ],
        dtype=F,
    )
    goal = torch.tensor([[[3, 8.4]], [[3, 0]], [[4, 0]], [[0, 2]]], dtype=F)
    half = torch.full((4, 2), 0.1)
    pose1, pose2 = pose0.clone(), pose0.clone()
    pose1[0, 0, :2] = torch.tensor([3.0, 4.0])
    pose2[0, 0, :2] = torch.tensor([3.0, 8.0])
    pose1[1, 0, :2] = torch.tensor([1.0, 0.0])
    pose2[1, 0, :2] = torch.tensor([2.0, 0.0])
    no = torch.zeros(4, 1, dtype=torch.bool)
    steps = [
        # pose, arrived, collided, done, truncated
        (pose1, no, torch.tensor([[False], [True], [False], [False]]), torch.tensor([0, 1, 0, 1.0]).bool()),
        (pose2, torch.tensor([[True], [False], [False], [False]]), no, torch.ones(4, dtype=torch.bool)),
    ]
    truncated = [torch.zeros(4, dtype=torch.bool), torch.tensor([False, True, True, True])]
    tracker = EpisodeTracker(pose0, goal, half, dt=5.0, adversary_from=1)
    active = torch.ones(4, 2, dtype=torch.bool)
    for (pose, arrived, collided, done), trunc in zip(steps, truncated):
        tracker.update(pose, arrived, collided, done, trunc, active)
    return tracker


def test_tracker_records_hand_built_trajectories():
    rec = _four_rows().records()
    assert rec.outcome.tolist() == [SUCCESS, COLLISION, TIMEOUT, ABORTED]
    assert rec.travel_time.tolist() == pytest.approx([10.0, 5.0, 10.0, 5.0])
    assert rec.path_length.tolist() == pytest.approx([9.0, 1.0, 0.0, 0.0])
    assert rec.straight_distance.tolist() == pytest.approx([math.hypot(3, 8.4), 3.0, 4.0, 2.0])
    # Clearance = centre distance - 0.1 - 0.1, minimum while running.
    assert rec.min_separation.tolist() == pytest.approx(
        [3 - 0.2, 0.15 - 0.2, math.hypot(5, 5) - 0.2, 0.8], abs=1e-6
    )


def test_tracker_extra_time_is_the_summary_formula_on_the_live_tensors():
    # navrl-train's validation reads it from the tracker: travel time - max(d - r, 0) / v_ref.
    extra = _four_rows().extra_time(goal_radius=0.5, v_ref=2.0)[:, 0]
    bounds = [math.hypot(3, 8.4) - 0.5, 2.5, 3.5, 1.5]
    assert extra.tolist() == approx([t - b / 2.0 for t, b in zip([10.0, 5.0, 10.0, 5.0], bounds)])
    # The same numbers navrl-eval's metrics give from the records (the formula lives in both layers).
    assert extra.tolist() == approx(per_episode(_four_rows().records(), 0.5, 2.0)["extra_time"].tolist())


def test_summary_over_hand_built_records():
    out = summarize(_four_rows().records(), goal_radius=0.5, v_ref=1.0, bootstrap_samples=200)
    for name in ("success_rate", "collision_rate", "timeout_rate", "aborted_rate"):
        assert out[name] == 0.25
        assert out[f"{name}_ci"] == approx(list(wilson_interval(1, 4)))
    bound = math.hypot(3, 8.4) - 0.5  # straight line to the goal disc
    assert out["extra_time"] == approx(10.0 - bound)
    assert out["extra_distance"] == approx(9.0 - bound)
    assert out["average_speed"] == approx(0.9)
    # One successful record: every bootstrap resample that holds it gives the same mean.
    assert out["extra_distance_ci"] == approx([9.0 - bound] * 2)
    seps = [2.8, -0.05, math.hypot(5, 5) - 0.2, 0.8]
    assert out["min_separation"] == approx(sum(seps) / 4)
    low, high = out["min_separation_ci"]
    assert min(seps) <= low < out["min_separation"] < high <= max(seps)


def test_v_ref_scales_the_time_lower_bound():
    rec = _four_rows().records()
    bound = math.hypot(3, 8.4) - 0.5
    assert summarize(rec, 0.5, v_ref=2.0, bootstrap_samples=20)["extra_time"] == approx(10 - bound / 2)


def test_inactive_adversaries_do_not_count_and_stopped_navigators_do():
    pose = torch.tensor([[[0, 0, 0], [1, 0, 0], [0, 0.5, 0]]], dtype=F)
    half = torch.full((1, 3), 0.1)
    both = torch.ones(1, 3, dtype=torch.bool)
    assert separation(pose, half, 2, both)[0].tolist() == pytest.approx([0.3, 0.8])
    gone = torch.tensor([[True, True, False]])
    assert separation(pose, half, 2, gone)[0].tolist() == pytest.approx([0.8, 0.8])
    tracker = EpisodeTracker(pose, torch.tensor([[[5.0, 0], [5.0, 1]]]), half, 0.1, adversary_from=2)
    assert tracker._present(torch.tensor([[False, True, False]])).tolist() == [[True, True, False]]


def test_multi_robot_rows_score_each_robot_and_freeze_finished_ones():
    # One row, two robots: robot 0 arrives at step 1 and then "moves" (frozen); robot 1 at step 2.
    pose0 = torch.tensor([[[0, 0, 0], [0, 5, 0]]], dtype=F)
    goal = torch.tensor([[[1, 0], [2, 5]]], dtype=F)
    tracker = EpisodeTracker(pose0, goal, torch.full((1, 2), 0.1), 0.1, adversary_from=2)
    p1 = torch.tensor([[[1, 0, 0], [1, 5, 0]]], dtype=F)
    p2 = torch.tensor([[[3, 0, 0], [2, 5, 0]]], dtype=F)
    f = torch.tensor([False])
    tracker.update(
        p1,
        torch.tensor([[True, False]]),
        torch.zeros(1, 2, dtype=torch.bool),
        f,
        f,
        torch.tensor([[False, True]]),
    )
    tracker.update(
        p2,
        torch.tensor([[False, True]]),
        torch.zeros(1, 2, dtype=torch.bool),
        ~f,
        f,
        torch.tensor([[False, False]]),
    )
    rec = tracker.records()
    assert rec.outcome.tolist() == [SUCCESS, SUCCESS]
    assert rec.path_length.tolist() == pytest.approx([1.0, 2.0])
    assert rec.travel_time.tolist() == pytest.approx([0.1, 0.2])
    only_second = tracker.records(torch.tensor([False, True]))
    assert len(only_second) == 1 and only_second.agent.tolist() == [1]


def test_bootstrap_is_seeded_and_resamples_whole_rows():
    rng = np.random.default_rng(1)
    values, groups = rng.normal(size=60), np.repeat(np.arange(20), 3)
    mask = np.ones(60, dtype=bool)
    a = bootstrap_mean_interval(values, mask, groups, samples=500, seed=7)
    assert a == bootstrap_mean_interval(values, mask, groups, samples=500, seed=7)
    assert a[0] < values.mean() < a[1]
    # Rows whose 3 records are identical: resampling rows or records gives the same width only if
    # grouping is ignored; resampling rows sees 20 draws, so the interval is wider than for 60.
    tied = np.repeat(rng.normal(size=20), 3)
    by_row = bootstrap_mean_interval(tied, mask, groups, samples=2000, seed=0)
    by_record = bootstrap_mean_interval(tied, mask, np.arange(60), samples=2000, seed=0)
    assert (by_row[1] - by_row[0]) > 1.4 * (by_record[1] - by_record[0])
    assert all(math.isnan(v) for v in bootstrap_mean_interval(values, ~mask, groups))


def test_json_safe_turns_every_nested_non_finite_float_into_null():
    import json
    import math

    from navrl.evaluation.report import json_safe

    value = {"a": math.nan, "b": [1.0, math.inf, {"c": (-math.inf, 2)}], "d": "x"}
    text = json.dumps(json_safe(value), allow_nan=False)  # raises on any NaN/inf left
    assert json.loads(text) == {"a": None, "b": [1.0, None, {"c": [None, 2]}], "d": "x"}
