# @package _global_
# The robust recipe (experiment=robust) at twice the budget: tau 0 -> 1 over the first 400 of 600
# iterations, 2.46M frames (~40 min on 2 cores, quiet). Session 5 measured it on the robustness
# suite: mean 43% [42, 43] vs 40% [39, 40] for the same seed at 1.23M frames (docs/results.md).
# Reproduce navrl_robust_long with
#   navrl-train experiment=robust_long schedule=sigmoid
defaults:
  - robust
  - _self_

name: robust_long
iterations: 600
schedule:
  horizon: 400
