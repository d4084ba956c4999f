# @package _global_
# Ablation row (use with experiment=ablation). The robust recipe plus self-play rows for the
# navigator: 8 envs of 6 random robots (central 8 m of the arena), every robot the learned
# navigator, collected beside the game; their loss joins the navigator's at weight 0.5. The game's
# frame budget is every row's; the scene rows come on top (512 env-steps, 3 072 robot-steps an
# iteration on top of the ablation's 4 096).
defaults:
  - override /schedule: sigmoid
  - override /algo: ppo_tuned

env:
  opponents:
    scripted_fraction: 0.4
    tau_rehearsal: 0.25
model:
  privileged_critic: true
scene_rows:
  envs: 8
  loss_weight: 0.5
