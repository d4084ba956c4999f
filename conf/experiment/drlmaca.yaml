# @package _global_
# The DRLMACA baseline (Long et al. 2018): the same conv policy shared by all robots, no adversaries,
# random starts and goals (the circle layout is conf/scenario/circle.yaml).
# Session 2 shipped 120 iterations (23% of robots arrived in training: not a fair baseline); the
# issue asks for >= 90% in swap6 on its own, so the budget is 600 iterations (3.7M robot-steps) and
# the iteration kept is the best on swap6 and circle, scored every 25 iterations (best_policy.pt).
defaults:
  - override /scenario: random
  - override /algo: ppo_tuned
  - override /schedule: constant

name: drlmaca
iterations: 600
checkpoint_every: 10
scenario:
  n_navigators: 6
collector:
  envs_per_worker: 16
validation:
  every: 25
  start_tau: 0.0  # tau stays 0 (no adversaries): validate from the first snapshot on
  opponents: []
  scenes: [swap6, circle]
model:
  precision: fp32  # pinned: its documented runs were fp32 (auto: conf/model/paper.yaml)
