# @package _global_
# Ablation row (use with experiment=ablation). The robust recipe with adversaries on a slower
# timescale: their Adam steps use a quarter of the navigator's learning rate, so the protagonist
# meets opponents that change less between iterations.
defaults:
  - override /schedule: sigmoid
  - override /algo: ppo_tuned

env:
  opponents:
    scripted_fraction: 0.4
    tau_rehearsal: 0.25
model:
  privileged_critic: true
algo:
  adversary_lr_scale: 0.25
