"""ROS 2 node: /scan (LaserScan), /odom (Odometry), /goal_pose (PoseStamped) -> /cmd_vel (Twist) at 50 Hz.

``rclpy`` is an optional import, loaded inside :func:`main` only: this module (and its
:class:`CommandBridge`, which holds all the message handling) imports without ROS, so it is tested
on rosbag2 files written with the pure-Python ``rosbags`` package.

Run (ROS 2 sourced, navrl installed in the same Python)::

    python3 -m navrl.deploy.ros_node --config conf/deploy/turtlebot3.yaml policy=exported/navigator.onnx
    ros2 launch navrl/deploy/launch/navrl.launch.py policy:=exported/navigator.onnx

The goal is taken in the odometry frame (no tf lookup): send it in ``odom`` or see the README.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from navrl.config.deploy_schema import DeployConfig, load_deploy
from navrl.config.schema import ConfigError
from navrl.deploy.controller import Odometry2D, ScanController
from navrl.deploy.preprocess import yaw_from_quaternion


def stamp_seconds(header: Any) -> float:
    """``std_msgs/Header`` stamp -> seconds (float)."""
    return header.stamp.sec + header.stamp.nanosec * 1e-9


class CommandBridge:
    """ROS messages (any objects with the ROS field names) -> ScanController -> (v, omega) per tick.

    Times ``now`` are seconds on one clock (the node's, or the bag's); a tick publishes zero while a
    scan, odometry or goal is missing or older than its timeout, and :attr:`reason` says why.
    """

    def __init__(self, controller: ScanController) -> None:
        self.controller = controller
        self.cfg: DeployConfig = controller.cfg
        self.odom: Odometry2D | None = None
        self.odom_frame = ""
        self.goal: tuple[float, float] | None = None
        self.goal_frame = ""
        self._scan_time = self._odom_time = -float("inf")
        self.scan_error = ""  # why the latest scan was dropped ("" when it was good)
        self.reason = "waiting for a scan"

    def on_scan(self, msg: Any, now: float) -> None:
        """sensor_msgs/LaserScan: a new LIDAR frame (stamped with the scan's header time). A
        malformed scan is dropped and the robot stops until a good one arrives."""
        try:
            self.controller.observe_scan(
                msg.ranges, float(msg.angle_min), float(msg.angle_increment), stamp_seconds(msg.header)
            )
        except Exception as err:  # an exception here would end rclpy.spin: stop and say why instead
            self._scan_time = -float("inf")
            self.scan_error = f"bad scan on {self.cfg.scan_topic} dropped: {err}"
            return
        self.scan_error = ""
        self._scan_time = now

    def on_odom(self, msg: Any, now: float) -> None:
        """nav_msgs/Odometry: planar pose in its frame, forward and yaw speed of the base."""
        try:
            p, q, t = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist
            yaw = yaw_from_quaternion(float(q.x), float(q.y), float(q.z), float(q.w))
            odom = Odometry2D(float(p.x), float(p.y), yaw, float(t.linear.x), float(t.angular.z))
        except Exception:  # a malformed message: keep none, the tick stops for want of odometry
            self.odom, self._odom_time = None, -float("inf")
            return
        self.odom = odom
        self.odom_frame = msg.header.frame_id
        self._odom_time = now

    def on_goal(self, msg: Any) -> None:
        """geometry_msgs/PoseStamped: the goal position, read in the odometry frame."""
        try:
            self.goal = (float(msg.pose.position.x), float(msg.pose.position.y))
        except Exception:  # a malformed goal: drop it, the tick stops and waits for the next one
            self.goal = None
            return
        self.goal_frame = msg.header.frame_id

    def goal_frame_mismatch(self) -> bool:
        """Whether the goal was stamped in another frame than the odometry (no transform is applied)."""
        return bool(self.goal_frame and self.odom_frame and self.goal_frame != self.odom_frame)

    def tick(self, now: float) -> tuple[float, float]:
        """The command (v m/s, omega rad/s) to publish at time ``now`` (s)."""
        c = self.cfg
        if self.scan_error:
            self.reason = self.scan_error
        elif now - self._scan_time > c.scan_timeout_s:
            self.reason = f"no scan on {c.scan_topic} for {c.scan_timeout_s} s"
        elif self.odom is None or now - self._odom_time > c.odom_timeout_s:
            self.reason = f"no odometry on {c.odom_topic} for {c.odom_timeout_s} s"
        elif self.goal is None:
            self.reason = f"waiting for a goal on {c.goal_topic}"
        else:
            self.reason = ""
            return self.controller.command(self.odom, self.goal)
        return 0.0, 0.0


def parse_args(argv: list[str]) -> tuple[str | None, list[str]]:
    """``--config PATH`` and ``key=value`` overrides of DeployConfig (ROS arguments removed first)."""
    parser = argparse.ArgumentParser(description="navrl navigator as a ROS 2 node")
    parser.add_argument("--config", default=None, help="conf/deploy/*.yaml (default: DeployConfig)")
    parser.add_argument("overrides", nargs="*", help="key=value, e.g. policy=exported/navigator.onnx")
    args = parser.parse_args(argv)
    return args.config, args.overrides


def main(argv: list[str] | None = None) -> None:
    """Entry point: spins the node until Ctrl-C, then publishes a zero command."""
    try:
        import rclpy
        from geometry_msgs.msg import PoseStamped, Twist
        from nav_msgs.msg import Odometry
        from rclpy.qos import qos_profile_sensor_data
        from rclpy.utilities import remove_ros_args
        from sensor_msgs.msg import LaserScan
    except ImportError as err:
        sys.exit(f"navrl ROS node: needs ROS 2 (rclpy) sourced in this shell: {err}")

    full = sys.argv if argv is None else [sys.argv[0], *argv]
    rclpy.init(args=full)
    config, overrides = parse_args(remove_ros_args(full)[1:])
    try:
        cfg = load_deploy(config, overrides)
        bridge = CommandBridge(ScanController.from_config(cfg))
    except ConfigError as err:  # one line naming the key, as the other CLIs print it
        rclpy.shutdown()
        sys.exit(f"navrl ROS node: {err}")
    node = rclpy.create_node("navrl_navigator")
    log = node.get_logger()
    clock = node.get_clock()

    def now() -> float:
        return clock.now().nanoseconds * 1e-9

    def on_goal(msg: Any) -> None:
        bridge.on_goal(msg)
        log.info(f"goal ({msg.pose.position.x:.2f}, {msg.pose.position.y:.2f}) in {msg.header.frame_id!r}")
        if bridge.goal_frame_mismatch():
            log.warn(f"goal frame {bridge.goal_frame!r} is not the odometry frame {bridge.odom_frame!r}")

    # The LDS driver publishes /scan best-effort: a reliable subscription would never connect.
    node.create_subscription(
        LaserScan, cfg.scan_topic, lambda m: bridge.on_scan(m, now()), qos_profile_sensor_data
    )
    node.create_subscription(Odometry, cfg.odom_topic, lambda m: bridge.on_odom(m, now()), 10)
    node.create_subscription(PoseStamped, cfg.goal_topic, on_goal, 10)
    publisher = node.create_publisher(Twist, cfg.cmd_topic, 10)
    last_reason = [None]

    def publish(v: float, omega: float) -> None:
        msg = Twist()
        msg.linear.x, msg.angular.z = float(v), float(omega)
        publisher.publish(msg)

    def on_timer() -> None:
        publish(*bridge.tick(now()))
        if bridge.reason != last_reason[0]:
            last_reason[0] = bridge.reason
            log.info(bridge.reason or "driving")

    node.create_timer(1.0 / cfg.control_rate_hz, on_timer)
    log.info(f"policy {cfg.policy}: {cfg.scan_topic}, {cfg.odom_topic}, {cfg.goal_topic} -> {cfg.cmd_topic}")
    try:
        rclpy.spin(node)
    except KeyboardInterrupt:
        pass
    finally:
        publish(0.0, 0.0)
        node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()


if __name__ == "__main__":
    main()
