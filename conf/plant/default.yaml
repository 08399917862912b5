# @package sim
# The ground-truth plant: what every closed loop needs (docs/simulator.md). It lands at `sim`, beside
# the data-generation keys of conf/sim/, so `sim.dt`, `sim.mismatch.*`, ... work in every stage.
dt: 0.01                 # control period, zero-order hold of the torque [s]
substeps: 10             # RK4 (Munthe-Kaas) steps per control period [-]
torque_limit: 5.0        # |u| saturation per joint [N m]
theta0: [3.141592653589793, 0.67, 0.53, -2.23, 0.0, 0.0]   # initial joint angles, at rest [rad]
mismatch:                # plant = nominal robot x scale (the paper's 20 % case uses 1.2)
  mass_scale: 1.0        # [-]
  inertia_scale: 1.0     # [-]
disturbance:             # Delta_m(t) = amplitude (sin 20t + cos 10t - exp(-0.1 t)) on every joint
  enabled: false
  amplitude: 0.01        # [N m]
  phase: 0.0             # time shift: the plant feels Delta_m(t + phase) [s]
