# @package _global_
# Ablation row (use with experiment=ablation). The reference row: sigmoid schedule, all three paradigms, MLP adversaries, tuned PPO.
{}
