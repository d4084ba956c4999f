# The authors' code: logistic(i / 5 - 30), i.e. centred at 150 with temperature 5.
defaults:
  - schedule_schema
  - _self_

name: sigmoid
horizon: 300
center: 150
temperature: 5.0
