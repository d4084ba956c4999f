# The oracle planner (controller/oracle.yaml; its other keys keep their defaults) seeing only the
# adversaries that have a corner within the LIDAR's range (env.lidar.max_range) of the robot,
# occlusion ignored: the ceiling for a controller that sees no farther than its LIDAR.
defaults:
  - oracle_schema
  - _self_

name: oracle_lidar_range
sensing: lidar_range
