# navrl-train: the paper's method (PPO along a path-following curriculum) on the Markov game.
defaults:
  - env: default
  - scenario: mixed
  - schedule: discrete
  - algo: ppo_paper
  - model: paper
  - collector: default
  - logger: csv
  - _self_
  - experiment: null
  - ablation: null  # a row of the ablation study (conf/ablation/, with experiment=ablation)

name: default
seed: 0
iterations: 100
checkpoint_every: 10
eval_episodes: 200
resume: null
threads: 0
train_device: cpu  # models, GAE, losses; collector.device is where envs step ("auto": cuda if present)

hydra:
  run:
    dir: outputs/${name}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: multirun/${name}/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.override_dirname}
  job:
    chdir: false
