# @package _global_
# Ablation row (use with experiment=ablation). The robust recipe on the path-following clock gated
# on learning progress (schedule=progress): tau moves along the linear path once the protagonist's
# training success has stopped rising or falling at the current tau, whatever its level, with
# min_pace 0.5 as a deadline.
defaults:
  - override /schedule: progress
  - override /algo: ppo_tuned

env:
  opponents:
    scripted_fraction: 0.4
    tau_rehearsal: 0.25
model:
  privileged_critic: true
