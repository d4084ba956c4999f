# @package _global_
# The paper's setting: mixed paradigms, the authors' PPO constants, tau from 0 to 1 (discrete).
name: paper
iterations: 300
checkpoint_every: 10
schedule:
  horizon: 200
collector:
  envs_per_worker: 64
