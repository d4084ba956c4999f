"""deploy.guard: the LIDAR planner filtering the deployed policy's command on the robot."""

from __future__ import annotations

import math

import pytest
import torch

from navrl.config.deploy_schema import DeployConfig, load_deploy
from navrl.config.schema import ConfigError
from navrl.deploy.controller import Odometry2D, ScanController
from navrl.deploy.guard import ScanGuard, guard_env
from navrl.deploy.runtime import TorchRunner
from tests.deploy.conftest import META, Constant

STEP = 2 * math.pi / 360


def _scan(person_at: float | None = None) -> torch.Tensor:
    """An LDS-style scan: no echo, or a person 40 cm wide (beams -2..2) straight ahead."""
    ranges = torch.full((360,), math.inf)
    if person_at is not None:
        ranges[torch.arange(-2, 3)] = person_at
    return ranges


def _drive(ctl: ScanController, scans: list[torch.Tensor]) -> tuple[float, float]:
    for i, scan in enumerate(scans):
        ctl.observe_scan(scan, 0.0, STEP, stamp=i * ctl.frame_interval)
    return ctl.command(Odometry2D(0.0, 0.0, 0.0), goal=(5.0, 0.0))


def test_the_guard_plans_in_the_policys_units():
    env = guard_env(META)
    assert (env.dt, env.lidar.n_beams, env.lidar.n_frames, env.lidar.max_range) == (0.1, 360, 3, 3.5)
    lim = env.limits
    assert (lim.navigator_v_min, lim.navigator_v_max, lim.navigator_omega_max) == (0.0, 1.0, 1.0)


def test_the_guard_keeps_a_free_way_and_overrides_driving_into_a_person():
    straight = TorchRunner(Constant(1.0, 0.0))
    guarded = ScanController(straight, META, DeployConfig(guard="lidar_guard"))
    plain = ScanController(straight, META, DeployConfig())
    # Nobody near: the policy's command, scaled to the robot, stands.
    assert _drive(guarded, [_scan()] * 3) == pytest.approx(_drive(plain, [_scan()] * 3))
    # A person standing 2 m ahead (taken for a 0.5 m/s chaser at worst): straight on collides and
    # turning away does not, so the guard turns the robot, within the robot's limits.
    v, omega = _drive(guarded, [_scan(2.0)] * 3)
    assert _drive(plain, [_scan(2.0)] * 3) == pytest.approx((0.26, 0.0))
    assert abs(omega) > 0.1 and 0.0 <= v <= 0.26 and abs(omega) <= 1.82


def test_the_guard_and_its_options_are_validated():
    with pytest.raises(ConfigError, match=r"deploy\.guard"):
        load_deploy(None, ["guard=orca"])
    with pytest.raises(ConfigError, match=r"deploy\.guard_options"):
        load_deploy(None, ["guard_options.escape_steps=2"])
    with pytest.raises(ConfigError, match=r"deploy\.guard_options"):
        ScanGuard(META, "lidar_guard", {"no_such_key": 1})
    with pytest.raises(ConfigError, match=r"deploy\.guard_options\.guide"):
        ScanGuard(META, "lidar_guard", {"guide": "navrl_discrete"})
    escape = ScanGuard(META, "lidar_guard", {"guide_override": "escape", "escape_steps": 2})
    assert (escape.planner.cfg.guide_override, escape.planner.cfg.escape_steps) == ("escape", 2)


def test_the_guard_plans_once_per_scan_unless_asked_at_every_command(monkeypatch):
    from navrl.baselines.lidar_planner import LidarPlanner

    calls = []
    plan = LidarPlanner.forward
    monkeypatch.setattr(LidarPlanner, "forward", lambda self, td: calls.append(1) or plan(self, td))
    odom, goal = Odometry2D(0.0, 0.0, 0.0), (5.0, 0.0)
    for each, planned in ((False, 1), (True, 3)):
        ctl = ScanController(
            TorchRunner(Constant(1.0, 0.0)), META, DeployConfig(guard="lidar_guard", guard_each_command=each)
        )
        calls.clear()
        first = _drive(ctl, [_scan(2.0)] * 3)
        # Two more commands before the next scan: the override holds, planned again only if asked.
        assert [ctl.command(odom, goal) for _ in range(2)] == [first, first]
        assert len(calls) == planned
    # A new scan with nobody near: planned again, and the policy's command is back.
    ctl.observe_scan(_scan(), 0.0, STEP, stamp=10.0)
    assert ctl.command(odom, goal) == pytest.approx((0.26, 0.0))
