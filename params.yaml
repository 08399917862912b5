# Knobs that DVC passes to the Hydra stages as explicit overrides (see dvc.yaml). Everything else
# lives in conf/; `dvc exp run -S sim.steps=1000` works because the value lands on the command line.
out_dir: outputs
seed: 0
sim:
  num_trajectories: 20
  steps: 5000
