defaults:
  - stage
  - tables: default
  - dkn: default
  - override hydra/job_logging: stdout
  - _self_
