defaults:
  - stage
  - robot: ffsr6
  - den: default
  - override hydra/job_logging: stdout
  - override hydra/launcher: joblib
  - _self_
mode: train              # train | evaluate (recompute test metrics from model.ckpt, write nothing)
hydra:
  launcher:
    n_jobs: 2            # a multirun sweep trains two models at a time (one torch thread each)
