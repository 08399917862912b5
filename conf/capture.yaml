# Stage capture (docs/robustness.md): `python -m pipelines.capture`. The episodes draw like the Monte Carlo
# study (mc.draws, mc.targets), on their own stream.
defaults:
  - stage
  - train: default         # training seeds (docs/seeds.md)
  - robot: ffsr6
  - plant: default
  - sim: default           # sim.excitation.theta_range: the box the models were trained on
  - controller: all
  - plugins: none
  - mc: default
  - readings: default      # other fair readings of the paper (every claim is tested under each)
  - capture: default
  - record: default
  - override hydra/job_logging: stdout
  - _self_
sim:
  substeps: 2              # RK4 step 5 ms, as the Monte Carlo study (the grasp is exact: an impulse)
controller:
  backend: auto           # the compiled step where it runs here and passes its self-check, else numpy (ffsr/backend.py)
