# Adaptive path-following (issue 11): the linear path over `horizon` iterations, whose clock
# advances only while the protagonist's smoothed training success rate is >= min_success; tau
# waits where the protagonist falls behind and moves on once it keeps up again. The clock also
# waits at tau = 0 until the protagonist first holds min_success (49 iterations in
# experiment=robust, seed 0), so tau lags a fixed schedule by at least that much: leave room for it
# in `horizon` (the session-21 screen used horizon 100 of 300 iterations).
defaults:
  - schedule_schema
  - _self_

name: linear
horizon: 60
unit: iterations
min_success: 0.5
smoothing: 0.9
# The share of each iteration the clock still adds while the protagonist is behind: a deadline (tau
# reaches 1 by horizon / min_pace at the latest). The session-21 screen ran with 0 (wait as long as
# it takes) and stalled at tau 0.88-0.97 on its 3 seeds. With 0.5 (session 23, one seed), training
# success held 0.5 on only 14 of 300 iterations, so the clock became a ~190-iteration linear ramp.
min_pace: 0.0
