# @package _global_
# Ablation row (use with experiment=ablation). The robust recipe with adversaries that stop
# learning after 75% of the iterations (they keep playing, frozen): the protagonist's last phase
# meets a fixed opponent.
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
  adversary_train_until: 0.75
