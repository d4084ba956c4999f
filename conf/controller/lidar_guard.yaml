# The LIDAR planner (controller/lidar_planner.yaml; its other keys keep their defaults) as a safety
# filter on the shipped student: navrl_robust_dagger's command is kept unless it scores guide_slack
# worse than the planner's best and that best is a command no model predicts to collide (session
# 44). Deployable: both read only the LIDAR frames, the goal and the robot's velocity.
defaults:
  - lidar_planner_schema
  - _self_

name: lidar_guard
guide: navrl_robust_dagger
guide_override: safe
