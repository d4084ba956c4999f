# @package _global_
# Ablation row (use with experiment=ablation). The reference: sigmoid schedule, all three paradigms,
# MLP adversaries, tuned PPO (experiment=ablation's choices, restated so the row stands alone).
defaults:
  - override /schedule: sigmoid
  - override /algo: ppo_tuned
