# N robots with random starts and goals (goal_distance from the start), min_spacing apart.
defaults:
  - scenario_schema
  - _self_

name: random
layout: random
n_navigators: 6
n_adversaries: 0
min_spacing: 0.3
# This share of the rows (drawn at each reset) is a ring crossing instead: the circle layout with
# its radius (U[ring_radius] m), centre, rotation and spacing drawn per row, goals antipodal.
ring_share: 0.0
ring_radius: [2.5, 4.0]
