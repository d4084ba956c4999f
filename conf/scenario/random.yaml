# N robots with random starts and goals (goal_distance from the start), min_spacing apart.
defaults:
  - scenario_schema
  - _self_

name: random
layout: random
n_navigators: 6
n_adversaries: 0
min_spacing: 0.3
