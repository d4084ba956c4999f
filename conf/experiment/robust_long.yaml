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
# Checkpoint selection (session 6): the score of the last iteration swings by 10+ points on the
# multi-robot circle between neighbouring snapshots (seed 1: 64-93% over iterations 400-600), so
# the run keeps the best validated iteration as best_policy.pt (what ships) beside policy.pt.
validation:
  every: 25
