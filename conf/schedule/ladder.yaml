# The authors' code: 4 levels (0, 1/3, 2/3, 1) 100 episodes apart.
defaults:
  - schedule_schema
  - _self_

name: ladder
horizon: 400
levels: 4
