# @package _global_
# Ablation row (use with experiment=ablation). No adversaries: the protagonist alone in the arena with random start and goal.
defaults:
  - override /scenario: random

scenario:
  n_navigators: 1
