defaults:
  - stage
  - tables: default
  - override hydra/job_logging: stdout
  - _self_
