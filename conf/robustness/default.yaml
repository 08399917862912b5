# The robustness map (docs/robustness.md): one-axis sweeps around the nominal cell, and a heat map over two
# axes. Every controller of controller.methods runs every unit (cell x episode) on the same draw (paired).
episodes: 30             # per cell of the one-axis sweeps [-]
duration: 10.0           # simulated time per episode (the fixed points settle in 1-3 s) [s]
disturbance_amplitude: 0.01                   # Delta_m's amplitude at disturbance = 1: the paper's [N m]
disturbance_phase: [0.0, 0.6283185307179586]  # time shift ~ U(0, 2 pi / 10), a period of cos 10t [s]
theta0_spread: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1]  # start = sim.theta0 + U(-s, s), inside the data's box [rad]
success_tolerance: 0.01  # success: mean EE error over the last success_window below this [m]
success_window: 1.0      # [s]
success_level: 0.9       # the sentences say where each controller's success falls below this [-]
psi_every: 10            # the DEN's Psi against the plant's J_g every this many steps [-]
confidence: 0.95         # level of the bootstrap and Wilson intervals [-]
bootstrap_resamples: 1000   # [-]
batch: 10                # units whose plants step in lockstep as one batch [-]
workers: 0               # processes; 0 = one per core (shard=-1), one (a single shard) [-]
shard: -1                # -1: every unit, then merge; k: only units u with u % num_shards == k [-]
num_shards: 4            # [-]
nominal:                 # the cell every one-axis sweep passes through: the Monte Carlo study's
  spread: 0.2            # each body's mass and inertia x U(0.8, 1.2) [-]
  heavier: 1.0           # [-]
  disturbance: 1.0       # x disturbance_amplitude [-]
  distance: inside       # inside | edge | beyond
axes:
  spread: [0.0, 0.1, 0.2, 0.3, 0.5]      # per-body uncertainty half-width [-]
  heavier: [1.0, 1.2, 1.5, 2.0, 3.0]     # every body x [-]
  disturbance: [1.0, 5.0, 20.0]          # x the paper's amplitude [-]
  distance: [inside, edge, beyond]
bands:                   # target configuration's largest joint offset / the data's half-range sim.excitation.theta_range
  inside: [0.0, 0.5]     # uniform in half the data's box, as the Monte Carlo study [-]
  edge: [0.9, 1.1]       # [-]
  beyond: [1.3, 1.6]     # [-]
heatmap:
  axes: [spread, heavier]
  episodes: 10           # per heat-map cell; 0 = no heat map [-]
targets:
  fixed_fraction: 0.5    # half fixed points (odd episodes), half circles (even episodes) [-]
  sigma_min: 0.1         # sigma_min(J_g) above the 5th percentile of the training data's (0.097) [m/rad]
  distance: [0.05, 0.25]   # p_ref(0) from the start EE [m]
  radius: [0.03, 0.08]   # circle radius [m]
  omega: 0.15707963267948966   # circle rate, eq. 35's pi / 20 [rad/s]
  max_tries: 1000        # rejection-sampling attempts per target [-]
