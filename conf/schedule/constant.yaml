# No curriculum: tau fixed (1.0 = hardest adversaries from the start; an ablation).
defaults:
  - schedule_schema
  - _self_

name: constant
horizon: 1
value: 1.0
