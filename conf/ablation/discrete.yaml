# @package _global_
# Ablation row (use with experiment=ablation). Schedule: discrete tau 0 / 0.5 / 1 in three equal phases.
defaults:
  - override /schedule: discrete
