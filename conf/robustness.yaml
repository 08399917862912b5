# Stage robustness (docs/robustness.md): `python -m pipelines.robustness`, or shards side by side:
# `python -m pipelines.robustness -m robustness.shard=0,1,2,3` (joblib here; hydra/launcher=submitit_slurm on
# a cluster), then `python -m pipelines.robustness` to merge (finished units are not recomputed).
defaults:
  - stage
  - train: default         # training seeds (docs/seeds.md)
  - robot: ffsr6
  - plant: default         # nominal plant; each cell scales the bodies and sets Delta_m
  - sim: default           # sim.excitation.theta_range: the box the models were trained on
  - controller: all
  - plugins: none
  - robustness: default
  - override hydra/job_logging: stdout
  - override hydra/launcher: joblib
  - _self_
sim:
  substeps: 2              # RK4 step 5 ms, as the Monte Carlo study (tests/control/test_monte_carlo.py)
controller:
  backend: auto           # the compiled step where it runs here and passes its self-check, else numpy (ffsr/backend.py)
