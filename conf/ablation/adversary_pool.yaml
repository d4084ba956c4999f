# @package _global_
# Ablation row (use with experiment=ablation). The robust recipe plus opponent diversity from the
# learners' history: 20% of the rows play one of 4 past snapshots of the learned adversaries (the
# oldest replaced every 10 of the row's 40 iterations; navrl/training/pool.py), left out of the
# adversaries' loss.
defaults:
  - override /schedule: sigmoid
  - override /algo: ppo_tuned

env:
  opponents:
    scripted_fraction: 0.4
    tau_rehearsal: 0.25
    pool_fraction: 0.2
    pool_slots: 4
model:
  privileged_critic: true
pool:
  every: 10
