# Training default: rows cycle through chasing, blocking, crossing (one batch mixes all three).
defaults:
  - scenario_schema
  - _self_

name: mixed
layout: adversarial
paradigms: [chasing, blocking, crossing]
n_navigators: 1
n_adversaries: 3
tau: 0.0
