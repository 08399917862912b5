defaults:
  - stage
  - train: default         # training seeds (docs/seeds.md)
  - tables: default
  - readings: default      # other fair readings of the paper (every claim is tested under each)
  - override hydra/job_logging: stdout
  - _self_
