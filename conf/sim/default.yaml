# Plant integration and the random-motion data of paper section 4 (docs/simulator.md).
dt: 0.01                 # control period, zero-order hold of the torque [s]
substeps: 10             # RK4 (Munthe-Kaas) steps per control period [-]
torque_limit: 5.0        # |u| saturation per joint [N m]
mismatch:                # plant = nominal robot x scale (the paper's 20 % case uses 1.2)
  mass_scale: 1.0
  inertia_scale: 1.0
disturbance:             # Delta_m(t) = amplitude (sin 20t + cos 10t - exp(-0.1 t)) on every joint
  enabled: false
  amplitude: 0.01        # [N m]
num_trajectories: 20     # random-motion runs [-]
steps: 5000              # control steps per run (50 s) [-]
excitation:
  dtheta_max: [1.0, 1.0, 1.0, 0.5, 0.5, 0.5]   # desired joint rates ~ U(-max, max) [rad/s]
  redraw_interval: 1.0   # new desired rates every ... [s], half-cosine blended
  time_constant: 0.05    # velocity-loop time constant; gain = H*(theta) / time_constant [s]
  theta0: [3.141592653589793, 0.67, 0.53, -2.23, 0.0, 0.0]   # initial joint angles [rad]
  theta_range: [0.6, 0.5, 0.5, 0.8, 0.8, 1.0]  # workspace box half-width around theta0 [rad]
  batch: 10              # trajectories integrated together in one process [-]
  workers: 0             # processes; 0 = one per core [-]
