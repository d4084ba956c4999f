# Adaptive path-following gated on learning progress (issue 11): the linear path over `horizon`
# iterations, whose clock runs once the protagonist's training success has settled at the current
# tau (a fast average within max_progress of a slow one) and holds while success is still rising or
# falling. Unlike the level gate (schedule=adaptive, min_success 0.5), it does not stall where the
# game's own ceiling sits below a threshold: near tau 1 training success is 0.35-0.49 on every
# seed screened. min_pace 0.5 is its deadline: tau reaches 1 by iteration 2 x horizon at the latest.
#   navrl-train experiment=robust schedule=progress schedule.horizon=100
defaults:
  - schedule_schema
  - _self_

name: linear
horizon: 100
unit: iterations
gate: progress
smoothing: 0.9
slow_smoothing: 0.98
max_progress: 0.05
min_pace: 0.5
# A floor under the gate (0: none): the clock also holds while the fast average is below it. With
# none, success flat at 0 in the first iterations reads as settled and the clock runs from the start
# (session 25's first seed ran so).
min_success: 0.0
