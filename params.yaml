# Knobs that DVC passes to the Hydra stages as explicit overrides (see dvc.yaml). Everything else
# lives in conf/; `dvc exp run -S sim.steps=1000` works because the value lands on the command line.
out_dir: outputs
seed: 0
sim:
  num_trajectories: 20
  steps: 5000
ablation:                # Tables 3-4: one DVC matrix stage per value
  den_layers: [1, 2, 3, 4]
  dkn_dims: [20, 30, 40, 50]
