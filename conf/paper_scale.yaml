# Stage paper_scale (docs/control.md, "The cases at the paper's scale"): `python -m pipelines.paper_scale`.
defaults:
  - stage
  - robot: ffsr6
  - plant: uncertain
  - sim: default           # sim.excitation.theta_range: the data's box
  - case: case1            # each case of scale.cases is composed from conf/case/case<n>.yaml
  - controller: all
  - plugins: none
  - scale: default
  - tables: default        # the paper's Tables 5-6
  - readings: default      # (tables.model_readings)
  - override hydra/job_logging: stdout
  - _self_
