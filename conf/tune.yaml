# Stage tune (docs/tuning.md): `python -m pipelines.tune controller=<name>`, one controller's gains tuned on the
# tuning draws (the Monte Carlo's distributions and simulation, a stream of their own), on training seed 0's models.
defaults:
  - stage
  - robot: ffsr6
  - plant: default         # nominal plant; each draw scales every body and draws Delta_m
  - sim: default
  - controller: tfo_mpc    # controller=<name>: the one tuned (a plug-in: controller.methods=[<name>])
  - plugins: none
  - mc: default            # the draws' distributions, the episode's duration and the success band
  - readings: default      # (mc.ablation.readings interpolates it; no reading runs here)
  - tune: default
  - override hydra/job_logging: stdout
  - _self_
sim:
  substeps: 2              # as the Monte Carlo study (conf/monte_carlo.yaml)
controller:
  backend: auto            # as the Monte Carlo study
