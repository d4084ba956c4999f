# One protagonist, 3 adversaries of the chasing paradigm.
defaults:
  - scenario_schema
  - _self_

name: chasing
layout: adversarial
paradigms: [chasing]
n_navigators: 1
n_adversaries: 3
tau: 0.0
