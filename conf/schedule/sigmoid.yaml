# tau = 1 / (1 + exp(-(i - E/2) / T)); temperature 1 is the paper's literal formula.
defaults:
  - schedule_schema
  - _self_

name: sigmoid
horizon: 60
unit: iterations
temperature: 1.0
