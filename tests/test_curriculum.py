"""tau schedules against their formulas."""

from __future__ import annotations

import math

import pytest

from navrl.curriculum import PathClock, Schedule


def test_discrete_three_equal_phases():
    s = Schedule("discrete", horizon=90)
    assert [s(i) for i in (0, 29.9, 30, 59, 60, 89, 90, 1000)] == [0, 0, 0.5, 0.5, 1, 1, 1, 1]


def test_linear_reaches_one_at_horizon_and_stays():
    s = Schedule("linear", horizon=300)
    assert s(0) == 0 and s(150) == pytest.approx(0.5) and s(300) == 1 and s(500) == 1


@pytest.mark.parametrize("temperature", [1.0, 5.0])
def test_sigmoid_formula(temperature):
    s = Schedule("sigmoid", horizon=100, temperature=temperature)
    for i in (0, 10, 49, 50, 51, 90, 100):
        assert s(i) == pytest.approx(1 / (1 + math.exp(-(i - 50) / temperature)))
    assert s(50) == 0.5


def test_authors_sigmoid_is_centred_at_150_with_temperature_5():
    s = Schedule("sigmoid", horizon=300, center=150, temperature=5.0)
    for i in (0, 100, 150, 200, 300):
        assert s(i) == pytest.approx(1 / (1 + math.exp(-(i / 5 - 30))))


def test_ladder_is_the_authors_four_levels_100_episodes_apart():
    s = Schedule("ladder", horizon=400, levels=4)
    for i in (0, 99, 100, 250, 300, 399, 400, 10_000):
        assert s(i) == pytest.approx(min(i // 100, 3) / 3)


def test_constant_and_bad_parameters():
    assert Schedule("constant", horizon=1, value=0.3)(123) == 0.3
    with pytest.raises(ValueError, match="name='cosine'"):
        Schedule("cosine", horizon=1)
    with pytest.raises(ValueError, match="horizon=0"):
        Schedule("linear", horizon=0)
    with pytest.raises(ValueError, match=r"value=1.5.*\[0, 1\]"):
        Schedule("constant", horizon=1, value=1.5)


def test_path_clock_stops_while_smoothed_success_is_below_threshold():
    clock = PathClock(min_success=0.5, smoothing=0.5)
    assert clock.advance(1, None) == 0  # no episode yet: nothing to hold, so no progress
    assert clock.advance(1, 0.2) == 0 and clock.success == pytest.approx(0.2)
    # 0.5 * 0.2 + 0.5 * 0.9 = 0.55 >= 0.5: this iteration counts.
    assert clock.advance(1, 0.9) == 1 and clock.success == pytest.approx(0.55)
    assert clock.advance(4, None) == 5  # no episode ended: the average holds, and so does the pace
    # 0.5 * 0.55 + 0.5 * 0.3 = 0.425 < 0.5: the clock stops and tau waits.
    assert clock.advance(1, 0.3) == 5 and clock.success == pytest.approx(0.425)
    s = Schedule("linear", horizon=10)
    assert s(clock.progress) == pytest.approx(0.5)


def test_path_clock_min_pace_is_a_deadline_while_behind():
    # Never at the threshold: a clock with min_pace 0.25 still covers a 10-iteration path in 40.
    clock = PathClock(min_success=0.9, smoothing=0.0, min_pace=0.25)
    progress = [clock.advance(1, 0.1) for _ in range(40)]
    assert progress[0] == pytest.approx(0.25) and progress[-1] == pytest.approx(10.0)
    assert Schedule("linear", horizon=10)(progress[-1]) == pytest.approx(1.0)
    assert clock.advance(1, 0.95) == pytest.approx(11.0)  # held again: the full step
    with pytest.raises(ValueError, match=r"min_pace=2.*\[0, 1\]"):
        PathClock(min_pace=2)


def test_path_clock_off_is_the_fixed_schedule_and_checkpoints_round_trip():
    clock = PathClock()  # min_success 0: always runs, whatever the success
    assert [clock.advance(1, x) for x in (0.0, None, 0.0)] == [1, 2, 3]
    other = PathClock(min_success=0.7)
    other.load_state_dict(PathClock(0.7, 0.9, progress=12.0, success=0.65).state_dict())
    assert (other.progress, other.success) == (12.0, 0.65)
    with pytest.raises(ValueError, match=r"min_success=1.5.*\[0, 1\]"):
        PathClock(min_success=1.5)
    with pytest.raises(ValueError, match=r"smoothing=1.0.*\[0, 1\)"):
        PathClock(smoothing=1.0)


def test_progress_gate_holds_while_success_rises_and_runs_once_it_settles():
    clock = PathClock(gate="progress", smoothing=0.5, slow_smoothing=0.75, max_progress=0.05)
    assert clock.advance(1, None) == 0  # no episode yet: no progress to read
    assert clock.advance(1, 0.2) == 1  # both averages start at the first rate: settled
    # Rising: fast 0.5*0.2 + 0.5*0.8 = 0.5, slow 0.75*0.2 + 0.25*0.8 = 0.35; gap 0.15 > 0.05: hold.
    assert clock.advance(1, 0.8) == 1
    assert (clock.success, clock.slow_success) == (pytest.approx(0.5), pytest.approx(0.35))
    # Still rising: fast 0.65, slow 0.4625, gap 0.1875: hold.
    assert clock.advance(1, 0.8) == 1
    # Success stays at 0.8: the fast average closes on it sooner than the slow one. By hand, the
    # gap after each further step is 0.178, 0.152, 0.123, 0.097, 0.075, 0.058 (held), then 0.044,
    # 0.033, ... (<= 0.05: the clock runs again).
    progress = [clock.advance(1, 0.8) for _ in range(12)]
    assert progress[:6] == [1] * 6
    assert progress[6:] == [2, 3, 4, 5, 6, 7]
    # A level gate would have run on every step: these rates sit above any threshold below 0.2.
    level = PathClock(min_success=0.1, smoothing=0.5)
    assert [level.advance(1, r) for r in (0.2, 0.8, 0.8)] == [1, 2, 3]


def test_progress_gate_holds_while_success_falls_and_min_pace_is_its_deadline():
    clock = PathClock(gate="progress", smoothing=0.5, slow_smoothing=0.9, max_progress=0.05, min_pace=0.25)
    clock.advance(1, 0.9)
    # Success drops (tau just rose): the fast average falls below the slow one by > 0.05, so the
    # clock slows to min_pace instead of pushing tau further while the protagonist is losing ground.
    assert clock.advance(1, 0.3) == pytest.approx(1.25)
    assert clock.success < clock.slow_success - 0.05
    with pytest.raises(ValueError, match=r"gate='slope'"):
        PathClock(gate="slope")
    with pytest.raises(ValueError, match=r"slow_smoothing=0.5.*\(smoothing, 1\)"):
        PathClock(gate="progress", smoothing=0.9, slow_smoothing=0.5)
    # The slow average travels with checkpoints; an older checkpoint (no slow average) still loads.
    other = PathClock(gate="progress")
    other.load_state_dict(clock.state_dict())
    assert (other.progress, other.success, other.slow_success) == (
        clock.progress,
        clock.success,
        clock.slow_success,
    )
    other.load_state_dict({"progress": 3.0, "success": 0.4})
    assert (other.progress, other.slow_success) == (3.0, None)


def test_progress_gate_takes_min_success_as_a_floor():
    # Success flat at 0: the averages agree, so without a floor the clock runs...
    free = PathClock(gate="progress", smoothing=0.5, slow_smoothing=0.75)
    assert [free.advance(1, 0.0) for _ in range(3)] == [1, 2, 3]
    # ...and with a floor of 0.2 a protagonist stuck at zero is held (at min_pace 0.5).
    floored = PathClock(gate="progress", smoothing=0.5, slow_smoothing=0.75, min_success=0.2, min_pace=0.5)
    assert [floored.advance(1, 0.0) for _ in range(3)] == [0.5, 1.0, 1.5]
    # Settled above the floor: it runs.
    settled = PathClock(gate="progress", smoothing=0.5, slow_smoothing=0.75, min_success=0.2)
    assert [settled.advance(1, 0.3) for _ in range(2)] == [1, 2]
