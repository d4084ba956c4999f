# @package _global_
# experiment=robust_long with the authors' 2 PPO epochs per iteration instead of 3 (ppo_paper's
# epochs; the rest of ppo_tuned unchanged): the update is ~70% of the long recipe's iteration, so
# this is the recipe inside an hour on 2 quiet cores (~54 min, validations included, against
# ~75 min). The recipe for re-shipping navrl_discrete / navrl_linear / navrl_sigmoid
# (`navrl-train experiment=robust_fast schedule=<rule> seed=<s>`). Session 13, seed 0 (sigmoid):
# suite 43% [42, 44] (robust_long's seeds 43.0-43.8%), swap6 96.1%, circle 99.3%.
defaults:
  - robust_long
  - _self_

name: robust_fast
algo:
  epochs: 2
