defaults:
  - logger_schema
  - _self_

backend: tensorboard
project: navrl
log_every: 1
