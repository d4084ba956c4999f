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
# Checkpoint selection (session 6): the multi-robot scenes swing by 10+ points between
# neighbouring snapshots (seed 1, circle: 60-93% over iterations 225-600) while the adversary sets
# move a few points, so the run keeps the best validated iteration as best_policy.pt (what ships)
# beside policy.pt. Seed 1 selected by hand this way: circle 94.6% vs 79.2% for the last iteration,
# swap6 94.4% vs 90.1%, suite mean 43% vs 44%.
validation:
  every: 25
  scenes: [swap6, circle]
