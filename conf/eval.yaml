# navrl-eval: every scenario x controller cell, `episodes` seeded episodes each, batched.
#   navrl-eval controllers=[navrl_discrete,orca,cadrl,drlmaca,straight] scenarios=[swap6,chasing,blocking,crossing]
defaults:
  - eval_schema
  - env: default
  - _self_

controllers: [navrl_discrete, orca, cadrl, drlmaca, straight]
scenarios: [swap6, chasing, blocking, crossing]
controller_options: {}
episodes: 200
seed: 0
time_limit: 60.0            # s simulated; swap6's straight-line lower bound is ~15 s
# Shipped name, path/to/policy.pt, `still` or `straight` (a chaser). Default: the adversaries shipped
# with navrl_discrete in December 2026, pinned (navrl/pretrained/suite/), so that re-shipping
# navrl_discrete changes no default evaluation (docs/results.md's tables were run against them).
adversary_policy: suite/cotrained_discrete
adversary_deterministic: false     # sampled adversary actions, as in training
navigator_deterministic: true
tau: 1.0
start_jitter: 0.0           # m, uniform on start x, y; > 0 varies fixed layouts (swap6, circle)
v_ref: 1.0                  # m/s, speed of the straight-line time lower bound
ci_level: 0.95
bootstrap_samples: 2000
keep_rows: 1                # rows per cell kept for trajectory plots / GIFs
figures: true
gif: false
gif_stride: 2
footprint_every: 1.0        # s between footprints (paper Fig. 5)
reward_logs:                # Fig. 4: the first existing file per schedule is used
  discrete: [navrl/pretrained/navrl_discrete.history.csv, docs/runs/discrete_tuned_s1/history.csv]
  linear: [navrl/pretrained/navrl_linear.history.csv]
  sigmoid: [navrl/pretrained/navrl_sigmoid.history.csv]
device: cpu
env:
  compile: false            # each cell is a new env shape; compiling each costs more than it saves

hydra:
  run:
    dir: outputs/eval/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: multirun/eval/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    chdir: false
