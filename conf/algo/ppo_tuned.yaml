# Faster-learning constants for small machines (larger steps, more epochs, shorter horizon).
defaults:
  - algo_schema
  - _self_

name: ppo_tuned
horizon: 64
gamma: 0.99
lmbda: 0.95
minibatch_size: 1024
epochs: 3
clip_epsilon: 0.2
lr: 3.0e-4
entropy_coeff: 1.0e-3
critic_coeff: 0.5
max_grad_norm: 0.5
normalize_advantage: true
# batch: the navigator's advantages standardised together; opponent: per (opponent kind, paradigm) cell
navigator_advantage_groups: batch
