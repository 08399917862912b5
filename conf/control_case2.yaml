defaults:
  - stage
  - robot: ffsr6
  - plant: uncertain
  - case: case2
  - controller: all
  - plugins: none
  - record: default
  - override hydra/job_logging: stdout
  - _self_
