# Stage verify (pipelines/verify.py): `python -m pipelines.verify`; not a DVC stage (it reads what they wrote).
defaults:
  - stage
  - verify: default
  - override hydra/job_logging: stdout
  - _self_
