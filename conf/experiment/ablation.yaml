# @package _global_
# The training budget of each ablation run (navrl-study ablation; docs/robustness.md "Ablations"):
# 40 iterations x 64 envs x 64 steps = 164k protagonist frames, about 3 minutes on 2 cores; tau
# follows the schedule over the first 123k frames (30 iterations) and stays at 1 for the rest.
# The rows of the study are conf/ablation/*.yaml; run them all, 3 seeds each, with
#   navrl-train -m experiment=ablation "ablation=glob(*)" seed=0,1,2
# then `navrl-study ablation sweep_dir=<the multirun dir>`.
defaults:
  - override /algo: ppo_tuned
  - override /schedule: sigmoid

name: ablation
iterations: 40
checkpoint_every: 20
eval_episodes: 50
schedule:
  unit: frames
  horizon: 122880
  temperature: 4096  # frames: one iteration, the paper's T = 1
collector:
  envs_per_worker: 64
algo:
  horizon: 64
model:
  precision: fp32  # pinned: its documented runs were fp32 (auto: conf/model/paper.yaml)
