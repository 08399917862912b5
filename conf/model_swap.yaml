# Stage model_swap (docs/seeds.md): `python -m pipelines.model_swap`. Each pairing of a DEN seed and a DKN seed
# runs the Monte Carlo study's main controllers on mc's draws; finished episodes are stored per input hash.
defaults:
  - stage
  - train: default         # training seeds (docs/seeds.md)
  - robot: ffsr6
  - plant: default
  - sim: default
  - controller: all
  - plugins: none
  - mc: default
  - readings: default      # other fair readings of the paper (every claim is tested under each)
  - model_swap: default
  - override hydra/job_logging: stdout
  - _self_
sim:
  substeps: 2              # RK4 step 5 ms, as the Monte Carlo study
controller:
  backend: auto           # the compiled step where it runs here and passes its self-check, else numpy (ffsr/backend.py)
