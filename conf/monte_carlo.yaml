# Stage monte_carlo (docs/monte_carlo.md): `python -m pipelines.monte_carlo`, or shards side by side:
# `python -m pipelines.monte_carlo -m mc.shard=0,1,2,3` (joblib here; hydra/launcher=submitit_slurm on a
# cluster), then `python -m pipelines.monte_carlo` to merge (finished episodes are not recomputed).
defaults:
  - stage
  - train: default         # training seeds (docs/seeds.md)
  - robot: ffsr6
  - plant: default         # nominal plant; each episode scales every body and draws Delta_m
  - sim: default           # sim.excitation.theta_range: the box the models were trained on
  - controller: all
  - plugins: none
  - mc: default
  - readings: default      # other fair readings of the paper (every claim is tested under each)
  - record: default
  - override hydra/job_logging: stdout
  - override hydra/launcher: joblib
  - _self_
sim:
  substeps: 2              # RK4 step 5 ms: the episode metrics agree with substeps=10 to 1e-8 (tests/test_monte_carlo.py)
controller:
  backend: auto           # the compiled step where it runs here and passes its self-check, else numpy (ffsr/backend.py)
