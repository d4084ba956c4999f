# @package _global_
# experiment=robust_long with the authors' 2 PPO epochs per iteration instead of 3 (ppo_paper's
# epochs; the rest of ppo_tuned unchanged). The update is ~65% of the long recipe's iteration, so
# it projects to ~47 min on 2 quiet cores (session 13, seed 1: medians collect 1.34 / GAE 0.17 /
# update 2.57 s an iteration, plus ~6 min of validations) against robust_long's ~69 measured in
# session 14 (a 3-epoch update there took 4.36 s, above 1.5 x 2.57: scale this one too). It costs
# robustness: seeds 0 / 1 (sigmoid) score 42.7 / 40.2% on the suite, 2.0 points [-3.9, -0.2] below
# robust_long's seeds (seed-level bootstrap, docs/results/robust/recipes_fast/), and seed 1's
# circle falls to 85.7% (13.7% collisions). Kept as the measured fast variant, not the recipe.
defaults:
  - robust_long
  - _self_

name: robust_fast
algo:
  epochs: 2
