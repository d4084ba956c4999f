"""Bad LaserScan / odometry / goal messages: a clear ValueError at the controller, a stop on the
robot, never an exception out of a ROS callback nor NaN in a command (benchmarks/fuzz_inputs.py
runs 10k of them; a sample runs here)."""

from __future__ import annotations

import math
import time
from types import SimpleNamespace

import numpy as np
import pytest
import torch

from benchmarks.fuzz_inputs import GOAL, GOOD_ODOM, _header, _odom_msg, run_scans
from navrl.config.deploy_schema import DeployConfig
from navrl.deploy.controller import Odometry2D, ScanController
from navrl.deploy.preprocess import ScanResampler, _nearest_on_circle
from navrl.deploy.ros_node import CommandBridge
from navrl.deploy.runtime import TorchRunner
from tests.deploy.conftest import META, Constant, StraightToGoal

INC = 2 * math.pi / 360


def controller(policy=None) -> ScanController:
    return ScanController(
        TorchRunner(policy if policy is not None else StraightToGoal()), META, DeployConfig()
    )


def scan_msg(ranges, angle_min=-math.pi, inc=INC, stamp=1.0):
    return SimpleNamespace(ranges=ranges, angle_min=angle_min, angle_increment=inc, header=_header(stamp))


def driving_bridge(policy=None) -> CommandBridge:
    """A bridge with good odometry and a goal 4 m ahead: it drives once it has a good scan."""
    bridge = CommandBridge(controller(policy))
    bridge.on_odom(GOOD_ODOM, 0.0)
    bridge.on_goal(GOAL)
    return bridge


def test_fuzzed_messages_never_crash():
    result = run_scans(200, seed=1, controller=controller())
    assert result["crash"] == 0, result["crash_examples"]
    # The sample exercises every outcome the robot can see.
    assert result["error"] > 20 and result["ok"] > 20 and result["stop"] > 0


@pytest.mark.parametrize(
    ("ranges", "angle_min", "inc", "stamp", "match"),
    [
        ([], -math.pi, INC, 1.0, "non-empty"),
        (np.zeros(0), -math.pi, INC, 1.0, "non-empty"),
        (np.ones((2, 180)), -math.pi, INC, 1.0, "non-empty list"),
        (None, -math.pi, INC, 1.0, "numbers|non-empty"),
        (["a", 1.0], -math.pi, INC, 1.0, "numbers"),
        (np.full(360, np.nan), -math.pi, INC, 1.0, "every reading of the scan is NaN"),
        (np.ones(360), -math.pi, 0.0, 1.0, "angle_increment"),
        (np.ones(360), -math.pi, math.nan, 1.0, "angle_increment"),
        (np.ones(360), math.nan, INC, 1.0, "angle_min"),
        (np.ones(360), math.inf, INC, 1.0, "angle_min"),
        (np.ones(360), -math.pi, INC, math.nan, "stamp"),
    ],
)
def test_malformed_scans_raise_value_error_and_the_robot_stops(ranges, angle_min, inc, stamp, match):
    ctl = controller()
    with pytest.raises(ValueError, match=match):
        ctl.observe_scan(ranges, angle_min, inc, stamp)
    assert ctl.frames is None  # nothing half-written
    # Through the ROS callback: no exception, a stop, and the reason says why.
    bridge = driving_bridge()
    bridge.on_scan(scan_msg(np.full(360, 2.0)), 0.0)
    assert bridge.tick(0.01)[0] > 0  # it was driving
    bridge.on_scan(scan_msg(ranges, angle_min, inc, stamp), 0.02)
    assert bridge.tick(0.03) == (0.0, 0.0)
    assert "bad scan" in bridge.reason
    # The next good scan resumes driving.
    bridge.on_scan(scan_msg(np.full(360, 2.0), stamp=2.0), 0.04)
    assert bridge.tick(0.05)[0] > 0 and bridge.reason == ""


def test_non_finite_odometry_or_goal_stops_the_robot():
    # Before: NaN odometry went through goal_polar into the policy and came out as a NaN command.
    bridge = driving_bridge()
    bridge.on_scan(scan_msg(np.full(360, 2.0)), 0.0)
    for bad in (math.nan, math.inf, -math.inf):
        bridge.on_odom(_odom_msg(bad, 0.0, 0.0, 0.0), 0.01)
        assert bridge.tick(0.02) == (0.0, 0.0)
        bridge.on_odom(_odom_msg(0.0, 0.0, 0.0, bad), 0.01)
        assert bridge.tick(0.02) == (0.0, 0.0)
    bridge.on_odom(GOOD_ODOM, 0.03)
    bridge.on_goal(
        SimpleNamespace(pose=SimpleNamespace(position=SimpleNamespace(x=math.nan, y=0.0)), header=GOAL.header)
    )
    assert bridge.tick(0.04) == (0.0, 0.0)
    bridge.on_goal(
        SimpleNamespace(pose=SimpleNamespace(position=SimpleNamespace(x="far", y=0.0)), header=GOAL.header)
    )
    assert bridge.tick(0.05) == (0.0, 0.0) and bridge.goal is None
    bridge.on_odom(SimpleNamespace(pose=None), 0.06)  # malformed: no exception, no odometry
    assert bridge.odom is None and bridge.tick(0.07) == (0.0, 0.0)


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_non_finite_policy_action_is_a_stop_not_full_speed(value):
    ctl = controller(Constant(value, 0.5))
    assert ctl.step(np.full(360, 2.0), -math.pi, INC, 0.0, Odometry2D(0, 0, 0), (3.0, 0.0)) == (0.0, 0.0)


def test_hostile_values_inside_a_scan_stay_within_zero_and_max_range():
    ctl = controller()
    ranges = np.array([np.nan, np.inf, -np.inf, -5.0, 0.0, 1e30, 1e300, 2.0] * 45)
    frame = ctl.preprocess_scan(ranges, -math.pi, INC)
    assert frame.shape == (360,) and bool(torch.isfinite(frame).all())
    assert bool((frame >= 0).all()) and bool((frame <= META.max_range).all())


def test_huge_scans_resample_in_bounded_time_and_memory():
    # Before: the nearest-reading map was a dense [n_beams, n_in] complex matrix (5.8 GB for 1e6).
    t0 = time.perf_counter()
    resample = ScanResampler(1_000_000, -math.pi, 2 * math.pi / 1_000_000)
    assert time.perf_counter() - t0 < 10.0
    out = resample(torch.linspace(0.5, 3.0, 1_000_000))
    assert out.shape == (360,) and bool(torch.isfinite(out).all())


def test_nearest_reading_equals_the_dense_search():
    rng = np.random.default_rng(0)
    for _ in range(200):
        angles = rng.uniform(-10, 10, int(rng.integers(1, 40)))
        if rng.random() < 0.5:  # regular scans of any direction and field of view
            angles = rng.uniform(-4, 4) + rng.choice([-1, 1]) * rng.uniform(1e-3, 1) * np.arange(angles.size)
        targets = 2 * math.pi / 360 * np.arange(360)
        gap = np.abs(np.angle(np.exp(1j * (targets[:, None] - angles[None, :]))))
        got = _nearest_on_circle(targets, angles)
        np.testing.assert_allclose(gap[np.arange(360), got], gap.min(axis=1), atol=1e-12)
