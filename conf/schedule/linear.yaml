# tau: linear rule over the first `horizon` iterations (paper Sec. III-A).
defaults:
  - schedule_schema
  - _self_

name: linear
horizon: 60
unit: iterations
