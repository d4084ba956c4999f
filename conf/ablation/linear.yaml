# @package _global_
# Ablation row (use with experiment=ablation). Schedule: tau linear from 0 to 1.
defaults:
  - override /schedule: linear
