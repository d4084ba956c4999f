# @package _global_
# Ablation row (use with experiment=ablation). The robust recipe on the adaptive path-following
# schedule: the linear path, whose clock runs only while the protagonist's smoothed training
# success is >= schedule.min_success (0.5), so tau never runs ahead of what it holds.
defaults:
  - override /schedule: adaptive
  - override /algo: ppo_tuned

env:
  opponents:
    scripted_fraction: 0.4
    tau_rehearsal: 0.25
model:
  privileged_critic: true
