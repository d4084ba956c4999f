defaults:
  - logger_schema
  - _self_

backend: none
project: navrl
log_every: 1
