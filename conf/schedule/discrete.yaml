# tau: discrete rule over the first `horizon` iterations (paper Sec. III-A).
defaults:
  - schedule_schema
  - _self_

name: discrete
horizon: 60
unit: iterations
