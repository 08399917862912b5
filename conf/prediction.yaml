# Stage prediction (pipelines/prediction.py): `python -m pipelines.prediction`.
defaults:
  - stage
  - plugins: none
  - prediction: default
  - dkn: default           # dkn.eval_steps: the horizon of Table 4's no-lifting row (prediction/dmdc.json)
  - override hydra/job_logging: stdout
  - _self_
