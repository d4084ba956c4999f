# @package _global_
# Ablation row (use with experiment=ablation). tau rehearsal: 25% of the rows draw their tau from
# U[0, tau] at reset, so weaker adversaries keep being met once the schedule has moved on.
defaults:
  - override /schedule: sigmoid
  - override /algo: ppo_tuned

env:
  opponents:
    tau_rehearsal: 0.25
