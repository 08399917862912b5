# Split of outputs/sim/trajectories.parquet, shuffled by seed: whole trajectories (default), or windows of
# `window` steps cut from every trajectory (split=window; docs/learning.md, the split study).
source: ''               # a trajectory parquet of your own (schema: docs/learning.md); '' = out_dir/sim/trajectories.parquet
split: trajectory        # trajectory | window
window: 250              # split=window: steps per window (2.5 s) [steps]
val_fraction: 0.15       # of the split units [-]
test_fraction: 0.15      # of the split units [-]
