# @package _global_
# Ablation row (use with experiment=ablation). No curriculum: tau = 1 (the hardest adversaries) from the first iteration.
defaults:
  - override /schedule: constant

schedule:
  value: 1.0
