# @package _global_
# Ablation row (use with experiment=ablation). Asymmetric actor-critic: the navigator critic also
# reads the privileged state; the actor (what is deployed) still sees LIDAR, goal and velocity only.
defaults:
  - override /schedule: sigmoid
  - override /algo: ppo_tuned

model:
  privileged_critic: true
