# One protagonist, 3 adversaries of the blocking paradigm.
defaults:
  - scenario_schema
  - _self_

name: blocking
layout: adversarial
paradigms: [blocking]
n_navigators: 1
n_adversaries: 3
tau: 0.0
