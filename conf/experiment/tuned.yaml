# @package _global_
# What the shipped navrl_{discrete,linear,sigmoid} policies used: tuned PPO, tau from 0 to 1 over
# the first 200 of 300 iterations (1.23M frames, 22-33 min on 2 cores). Reproduce one with
#   navrl-train experiment=tuned schedule=discrete   (or linear, sigmoid)
defaults:
  - override /algo: ppo_tuned

name: tuned
iterations: 300
checkpoint_every: 10
schedule:
  horizon: 200
collector:
  envs_per_worker: 64
model:
  precision: fp32  # pinned: its documented runs were fp32 (auto: conf/model/paper.yaml)
