defaults:
  - stage
  - dataset: default
  - override hydra/job_logging: stdout
  - _self_
