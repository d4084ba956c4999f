# @package _global_
# Ablation row (use with experiment=ablation), a ceiling rather than a candidate: the robust recipe
# whose navigator actor also reads every other agent's exact position and velocity beside its LIDAR
# (model.privileged_actor). Its distance to the robust row is what perfect perception of the
# adversaries is worth to the learner; navrl-export refuses the policy.
defaults:
  - override /schedule: sigmoid
  - override /algo: ppo_tuned

env:
  opponents:
    scripted_fraction: 0.4
    tau_rehearsal: 0.25
model:
  privileged_critic: true
  privileged_actor: true
