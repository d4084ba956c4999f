# TurtleBot3 Waffle Pi with its LDS-01 LIDAR, real-robot limits (SI units). Schema:
# navrl/config/deploy_schema.py (DeployConfig). Used by navrl/deploy/ros_node.py.
policy: exported/navigator.onnx   # navrl-export output; metadata in exported/navigator.json
v_max: 0.26          # m/s, Waffle Pi maximum linear speed
omega_max: 1.82      # rad/s, Waffle Pi maximum angular speed
speed_scale: 0.26    # command = 0.26 * policy action: the trained path at the real robot's speed
goal_tolerance: 0.2  # m, publish zero once this close to the goal
range_min: 0.12      # m, LDS-01 minimum range; closer readings are invalid
sensor_range_max: 3.5  # m, LDS-01 maximum range
scan_yaw_offset: 0.0   # rad, base_scan is aligned with base_link on a TurtleBot3
frame_interval_s: null # s between stacked frames; null = training dt / speed_scale
control_rate_hz: 50.0
scan_timeout_s: 0.5  # LDS-01 scans at 5 Hz; no scan for 0.5 s -> stop
odom_timeout_s: 0.5
threads: 1
guard: null          # lidar_guard: the LIDAR planner overrides commands it predicts to collide (~7-13 ms a step)
guard_options: {}    # its controller keys, e.g. {guide_override: escape}
guard_each_command: false  # false: the guard plans once per scan (LDS-01: 5 Hz), an override held until the next
scan_topic: /scan
odom_topic: /odom
goal_topic: /goal_pose
cmd_topic: /cmd_vel
