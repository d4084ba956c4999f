# The authors' code: linear over 300 episodes.
defaults:
  - schedule_schema
  - _self_

name: linear
horizon: 300
