# @package _global_
# Ablation row (use with experiment=ablation). Opponent diversity: 40% of the rows play scripted
# adversaries (pursuit, interception, goal-line blockers; navrl/game/scripted.py) instead of the
# learned ones; those rows are left out of the adversaries' loss.
defaults:
  - override /schedule: sigmoid
  - override /algo: ppo_tuned

env:
  opponents:
    scripted_fraction: 0.4
