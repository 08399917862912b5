defaults:
  - stage
  - robot: ffsr6
  - plant: default
  - sim: default
  - den: default
  - dkn: default
  - override hydra/job_logging: stdout
  - _self_
what: sim                # which benchmark: sim | learn | train
seconds: 3.0             # simulated time per measurement [s]
batches: [1, 10, 20, 40] # batch sizes to time [-]
epochs: 3                # training epochs per data-loading variant (train) [-]
