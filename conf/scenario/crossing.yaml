# One protagonist, 3 adversaries of the crossing paradigm.
defaults:
  - scenario_schema
  - _self_

name: crossing
layout: adversarial
paradigms: [crossing]
n_navigators: 1
n_adversaries: 3
tau: 0.0
