defaults:
  - stage
  - robot: ffsr6
  - plant: uncertain
  - sim: default
  - den: default
  - dkn: default
  - case: case1
  - controller: all
  - plugins: none
  - override hydra/job_logging: stdout
  - _self_
what: sim                # which benchmark: sim | learn | train | control | loop
seconds: 3.0             # simulated time per measurement [s]
batches: [1, 10, 20, 40] # batch sizes to time [-]
epochs: 3                # training epochs per data-loading variant (train) [-]
steps: 2000              # control steps per controller (control, loop: case 1, 20 s) [-]
repeats: 3               # clean episodes per controller and backend, interleaved; medians printed (loop) [-]
# lifted models (ffsr/learn/registry.py names) timed per call (learn) and run by both MPCs (control)
models: [linear, edmdc_poly2, edmdc_rbf100, dkn_d30, dkn_d30_multistep, dkn_d40_bz]
