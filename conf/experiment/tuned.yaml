# @package _global_
# What the shipped navrl_discrete policy used: tuned PPO, discrete tau over 450 iterations.
defaults:
  - override /algo: ppo_tuned

name: tuned
iterations: 700
checkpoint_every: 10
schedule:
  horizon: 450
collector:
  envs_per_worker: 64
