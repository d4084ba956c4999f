# @package _global_
# Ablation row (use with experiment=ablation). PPO constants: the authors' (horizon 128, lr 5e-5, clip 0.1, 2 epochs); 20 iterations of
# 128 steps keep the 164k-frame budget.
defaults:
  - override /algo: ppo_paper

iterations: 20
checkpoint_every: 10
algo:
  horizon: 128
