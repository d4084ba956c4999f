# @package _global_
# A few minutes on 2 cores, end to end: collection, per-group PPO, curriculum (tau 0 then 0.5),
# checkpoints, evaluation against tau=0 and tau=1 adversaries.
defaults:
  - override /algo: ppo_tuned

name: quick
iterations: 24
checkpoint_every: 8
eval_episodes: 50
schedule:
  horizon: 36
collector:
  envs_per_worker: 32
algo:
  horizon: 64
  minibatch_size: 1024
