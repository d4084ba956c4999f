# @package _global_
# Ablation row (use with experiment=ablation). The robust recipe with a time cost of -0.5 per
# second under way (env.rewards.time_weight; the paper has none): waiting out a crowd until the time
# limit, which the evaluation counts as a failure, now costs up to -10 instead of nothing.
defaults:
  - override /schedule: sigmoid
  - override /algo: ppo_tuned

env:
  opponents:
    scripted_fraction: 0.4
    tau_rehearsal: 0.25
  rewards:
    time_weight: -0.5
model:
  privileged_critic: true
