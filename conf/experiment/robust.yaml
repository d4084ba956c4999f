# @package _global_
# The robust recipe (issue 11): the tuned run (tau 0 -> 1 over the first 200 of 300 iterations,
# 1.23M frames, ~20 min on 2 cores) plus
#   - opponent diversity: 40% of the rows are driven by scripted adversaries with exact positions
#     (pursuit, interception, goal-line blockers; speed v_max(tau) x U[0.6, 1]), left out of the
#     learned adversaries' loss;
#   - tau rehearsal: 25% of the rows replay a weaker tau drawn from U[0, tau];
#   - an asymmetric critic: the navigator critic also reads the privileged state (the actor, what
#     is deployed, still sees LIDAR, goal and velocity only).
# Reproduce navrl_robust with
#   navrl-train experiment=robust schedule=sigmoid        (model.privileged_critic=false: without the critic)
defaults:
  - override /algo: ppo_tuned

name: robust
iterations: 300
checkpoint_every: 10
schedule:
  horizon: 200
collector:
  envs_per_worker: 64
env:
  opponents:
    scripted_fraction: 0.4
    tau_rehearsal: 0.25
model:
  privileged_critic: true
  precision: fp32  # pinned: its documented runs were fp32 (auto: conf/model/paper.yaml)
