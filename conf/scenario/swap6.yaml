# The authors' 6-robot swap: starts (+-7.73, +-2.07), (+-8, 0); each goal is the opposite start.
defaults:
  - scenario_schema
  - _self_

name: swap6
layout: swap6
n_navigators: 6
n_adversaries: 0
