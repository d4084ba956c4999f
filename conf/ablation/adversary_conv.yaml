# @package _global_
# Ablation row (use with experiment=ablation). Adversary network: the paper's conv variant instead of the authors' MLP.
defaults:
  - override /model: adversary_conv
