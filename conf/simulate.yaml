defaults:
  - stage
  - robot: ffsr6
  - plant: default
  - sim: default
  - record: default
  - override hydra/job_logging: stdout
  - _self_
