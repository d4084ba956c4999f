# @package _global_
# Ablation row (use with experiment=ablation). Adversary paradigms: chasing alone.
defaults:
  - override /scenario: chasing
