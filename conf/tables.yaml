defaults:
  - stage
  - train: default         # training seeds (docs/seeds.md)
  - robot: ffsr6           # the plant DK-FOSMC's knife edge is measured against
  - tables: default
  - override hydra/job_logging: stdout
  - _self_
