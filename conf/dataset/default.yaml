# Trajectory-wise split of outputs/sim/trajectories.parquet (whole trajectories, shuffled by seed).
val_fraction: 0.15       # of the trajectories [-]
test_fraction: 0.15      # of the trajectories [-]
