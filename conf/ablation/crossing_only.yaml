# @package _global_
# Ablation row (use with experiment=ablation). Adversary paradigms: crossing alone.
defaults:
  - override /scenario: crossing
