# N robots on a circle, each heading for the diametrically opposite point (Long et al.).
defaults:
  - scenario_schema
  - _self_

name: circle
layout: circle
n_navigators: 8
n_adversaries: 0
circle_radius: 4.0
