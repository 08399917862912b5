# `python -m pipelines.check` (pipelines/check.py); not a DVC stage: it reruns a slice of dvc.yaml's stages into a
# scratch folder and compares them with the committed run.
defaults:
  - stage
  - verify: default
  - check: default
  - override hydra/job_logging: stdout
  - _self_
