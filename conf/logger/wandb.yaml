defaults:
  - logger_schema
  - _self_

backend: wandb
project: navrl
log_every: 1
