# navrl-study sensitivity: each aggressiveness parameter swept on its own at evaluation time
# (paper Sec. IV), every controller on `scenarios`, `episodes` seeded episodes per point.
#   navrl-study sensitivity controllers=[navrl_sigmoid,cadrl,orca] scenario=chasing
defaults:
  - study_schema
  - env: default
  - suite: robust           # the adversary sets (conf/suite/): robust, or heldout
  - _self_

kind: sensitivity
controllers: [navrl_sigmoid, cadrl, orca, straight]
scenarios: [chasing]
episodes: 200
tau: 1.0                    # the other parameters stay at their tau=1 values while one is swept
adversary_policy: suite/cotrained_discrete   # pinned, as navrl-eval's default (conf/eval.yaml)
sweep:                      # parameter -> values (max_speed m/s, side m, rho2 1/m^2, tau)
  max_speed: [0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5]
  side: [0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4]
  rho2: [0.2, 1.0, 4.0, 16.0, 64.0, 250.0, 1000.0]
  tau: [0.0, 0.17, 0.33, 0.5, 0.67, 0.83, 1.0]
  # Sensors and crowds (parameters=[lidar_noise,beam_dropout,n_adversaries]): the navigators'
  # LIDAR range noise std (m), the probability that a beam reads "no return", adversaries per row.
  lidar_noise: [0.0, 0.02, 0.05, 0.1, 0.15, 0.2, 0.3]
  beam_dropout: [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6]
  n_adversaries: [1.0, 2.0, 3.0, 4.0, 5.0, 7.0, 9.0]   # floats: the sweep is typed list[float]
parameters: [max_speed, side, rho2, tau]   # which sweeps to run
# -- best_response: fresh adversaries trained against each frozen controller, then evaluated
#   navrl-study best_response "controllers=[navrl_sigmoid,cadrl,orca,straight]" \
#     "scenarios=[chasing,blocking,crossing]" adversary_policy=suite/cotrained_sigmoid best_response.frames=150000
best_response:
  frames: 200000            # training frames per (controller, seed), rounded up to whole iterations
  seeds: [0]                # the same seeds (adversary initialisation, env layouts) for every controller
  train_overrides: [algo=ppo_tuned]   # conf/train.yaml overrides (not scenario/schedule/seed/iterations)
figures: true
env:
  compile: false

hydra:
  run:
    dir: outputs/study/${kind}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: multirun/study/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    chdir: false
# -- robust: every controller against named adversary sets, all at tau = 1, on the same episodes
#   navrl-study robust "controllers=[navrl_sigmoid,cadrl,orca,drlmaca,straight]"
#   navrl-study robust suite=heldout ...   (strategies no shipped recipe trains against)
suite:
  cache_dir: null           # null: <run dir>/cells; point it at a kept folder to reuse cells across runs
  only: []                  # set names to run (empty: all)
  recipes: {}               # recipe -> its seeds: +suite.recipes.pool=[a.pt,b.pt,c.pt] (seeds resampled)
  from_results: []          # saved robust.json files: score their cells instead of running any
  rename: {}                # label -> the name its rows show: +suite.rename.floor_s1=navrl_robust_dagger
