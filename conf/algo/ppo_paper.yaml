# The authors' PPO constants (carl_server): horizon 128, batch 1024, 2 epochs, clip 0.1, lr 5e-5.
defaults:
  - algo_schema
  - _self_

name: ppo_paper
horizon: 128
gamma: 0.99
lmbda: 0.95
minibatch_size: 1024
epochs: 2
clip_epsilon: 0.1
lr: 5.0e-5
entropy_coeff: 5.0e-4
critic_coeff: 20.0
max_grad_norm: 0.5
normalize_advantage: true
# batch: the navigator's advantages standardised together; opponent: per (opponent kind, paradigm) cell
navigator_advantage_groups: batch
