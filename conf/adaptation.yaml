# Stage adaptation (docs/adaptation.md): `python -m pipelines.adaptation`. The capture scenario's draws
# (capture.*, mc.draws, mc.targets) and the robustness map's (robustness.*), fixed against adaptive.
defaults:
  - stage
  - robot: ffsr6
  - plant: default
  - sim: default           # sim.excitation.theta_range: the box the models were trained on
  - controller: all
  - plugins: none
  - mc: default
  - readings: default      # other fair readings of the paper (every claim is tested under each)
  - capture: default
  - robustness: default
  - adaptation: default
  - record: default
  - override hydra/job_logging: stdout
  - _self_
sim:
  substeps: 2              # RK4 step 5 ms, as the Monte Carlo study
controller:
  backend: auto           # the compiled step where it runs here and passes its self-check, else numpy (ffsr/backend.py)
