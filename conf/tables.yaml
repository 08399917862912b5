defaults:
  - stage
  - train: default         # training seeds (docs/seeds.md)
  - tables: default
  - override hydra/job_logging: stdout
  - _self_
