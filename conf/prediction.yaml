# Stage prediction (pipelines/prediction.py): `python -m pipelines.prediction`.
defaults:
  - stage
  - plugins: none
  - prediction: default
  - override hydra/job_logging: stdout
  - _self_
