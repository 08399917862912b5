# The random-motion data of paper section 4 (docs/simulator.md); the plant itself is conf/plant/.
num_trajectories: 20     # random-motion runs [-]
steps: 5000              # control steps per run (50 s) [-]
excitation:              # the random-rate reference
  dtheta_max: [1.0, 1.0, 1.0, 0.5, 0.5, 0.5]   # desired joint rates ~ U(-max, max) [rad/s]
  redraw_interval: 1.0   # new desired rates every ... [s], half-cosine blended
  theta_range: [0.6, 0.5, 0.5, 0.8, 0.8, 1.0]  # workspace box half-width around sim.theta0 [rad]
  batch: 10              # trajectories integrated together in one process [-]
  workers: 0             # processes; 0 = one per core [-]
velocity_loop:           # the data-generation controller (ffsr/datagen.py)
  time_constant: 0.05    # closed-loop time constant; gain = H*(theta) / time_constant [s]
