# @package _global_
# The robust recipe at twice the budget, with the two additions that kept the multi-robot scenes
# (sessions 9-12, docs/results.md): tau 0 -> 1 over the first 400 of 600 iterations (2.76M
# frames, ~75 min on 2 quiet cores before the channels-last convs, ~69 min measured with them in
# session 14, validations included; ~2.5-3 h on a Zen 1 AVX2 host, see README "Speed"). On top of
# experiment=robust:
#  - half the rows play scripted adversaries, drawn from pursuit, interception, goal-line blockers
#    and walkers that cross on their own paths (the suite's held-out families are not among them:
#    no standing crowds, no 1.5 m/s variants);
#  - 8 self-play rows of random 6-robot layouts (every robot the protagonist's policy), their
#    loss at half the weight of the game's;
#  - a fifth of the rows play one of 4 past snapshots of the learned adversaries, the oldest
#    replaced every 50 iterations.
# Three seeds (0, 1, 2): suite 43-44%, swap6 98.6-99.7%, circle 95.5-99.7%.
# Reproduce navrl_robust_long (seed 2, the median seed on the suite) with
#   navrl-train experiment=robust_long schedule=sigmoid seed=2
defaults:
  - robust
  - _self_

name: robust_long
iterations: 600
schedule:
  horizon: 400
env:
  opponents:
    strategies: [pursuit, lead, blocker, walker]
    scripted_fraction: 0.5
    pool_fraction: 0.2
    pool_slots: 4
pool:
  every: 50
scene_rows:
  envs: 8
  loss_weight: 0.5
# Checkpoint selection (session 6): the multi-robot scenes swing by 10+ points between
# neighbouring snapshots while the adversary sets move a few points, so the run keeps the best
# validated iteration as best_policy.pt (what ships) beside policy.pt.
validation:
  every: 25
  scenes: [swap6, circle]
