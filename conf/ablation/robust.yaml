# @package _global_
# Ablation row (use with experiment=ablation). experiment=robust's recipe at the ablation budget:
# scripted opponents (40% of rows), tau rehearsal (25%) and the privileged critic.
defaults:
  - override /schedule: sigmoid
  - override /algo: ppo_tuned

env:
  opponents:
    scripted_fraction: 0.4
    tau_rehearsal: 0.25
model:
  privileged_critic: true
