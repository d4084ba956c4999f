# Adaptive path-following (issue 11): the linear path over `horizon` iterations, whose clock
# advances only while the protagonist's smoothed training success rate is >= min_success; tau
# waits where the protagonist falls behind and moves on once it keeps up again.
defaults:
  - schedule_schema
  - _self_

name: linear
horizon: 60
unit: iterations
min_success: 0.5
smoothing: 0.9
