# @package _global_
# Ablation row (use with experiment=ablation). The robust recipe plus imitation of a privileged
# teacher on the navigator's own rows (teacher.*): the oracle planner restricted to what lies
# within the LIDAR's range labels each collected state, and the actor's deterministic command is
# pulled towards it with a weight decaying from 1 to 0 over the first three quarters of the run.
# The planner scores 60% on the suite at both sensing ranges (docs/results.md), the LIDAR
# policies 39-44%: the row asks how much of that gap PPO alone leaves.
defaults:
  - override /schedule: sigmoid
  - override /algo: ppo_tuned

env:
  opponents:
    scripted_fraction: 0.4
    tau_rehearsal: 0.25
model:
  privileged_critic: true
teacher:
  controller: oracle_lidar_range
  weight: 1.0
  until: 0.75
