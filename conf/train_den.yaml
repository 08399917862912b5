defaults:
  - stage
  - train: default         # training seeds (docs/seeds.md)
  - robot: ffsr6
  - den: default
  - override hydra/job_logging: stdout
  - override hydra/launcher: joblib
  - _self_
mode: train              # train | evaluate (recompute test metrics from model.ckpt, write nothing)
