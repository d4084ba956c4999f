# @package _global_
# A few minutes on 2 cores: learns to reach goals against weak adversaries.
name: quick
iterations: 12
checkpoint_every: 4
eval_episodes: 50
schedule:
  horizon: 12
collector:
  envs_per_worker: 32
algo:
  horizon: 64
  minibatch_size: 512
