# @package _global_
# A few minutes on 2 cores, end to end: collection, per-group PPO, curriculum, checkpoints, eval.
defaults:
  - override /algo: ppo_tuned

name: quick
iterations: 24
checkpoint_every: 8
eval_episodes: 50
schedule:
  horizon: 24
collector:
  envs_per_worker: 32
algo:
  horizon: 64
  minibatch_size: 1024
