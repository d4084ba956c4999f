# The Markov game alone (what navrl.make_env builds): env constants, scenario, batch, device, seed.
defaults:
  - env: default
  - scenario: mixed
  - _self_

num_envs: 64
device: cpu
seed: 0
