defaults:
  - logger_schema
  - _self_

backend: csv
project: navrl
log_every: 1
