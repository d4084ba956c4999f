# @package _global_
# Ablation row (use with experiment=ablation). Adversary paradigms: blocking alone.
defaults:
  - override /scenario: blocking
