# The Monte Carlo robustness study (docs/monte_carlo.md). Every controller of controller.methods runs
# every episode's draw (paired); draws are seeded per [seed, episode].
episodes: 100            # [-]
duration: 20.0           # simulated time per episode, as case 1 [s]
shard: -1                # -1: every episode, then merge; k: only episodes e with e % num_shards == k [-]
num_shards: 4            # [-]
workers: 0               # processes; 0 = one per core (shard=-1), one (a single shard) [-]
batch: 10                # episodes stepped in lockstep as one batch of plants; 1 = each variant alone [-]
success_tolerance: 0.01  # success: mean EE error over the last success_window below this [m]
success_window: 1.0      # [s]
confidence: 0.95         # level of the bootstrap and Wilson intervals [-]
bootstrap_resamples: 2000   # [-]
record: true             # rerun recordings of mc.reference's best, median and worst episode by RMSE, and of
                         # every controller on the median one (one comparison file)
reference: tfo_mpc       # the controller every other variant is paired against (the summary's paired tests)
diagnose: 10             # bad episodes per main controller rerun with their diagnostics, with its worst (docs/monte_carlo.md)
draws:
  mass_spread: 0.2       # each body's mass x U(0.8, 1.2), independently [-]
  inertia_spread: 0.2    # each body's inertia x U(0.8, 1.2), independently [-]
  disturbance_amplitude: [0.005, 0.02]        # Delta_m amplitude ~ U (the paper's 0.01 inside) [N m]
  disturbance_phase: [0.0, 0.6283185307179586]  # time shift ~ U(0, 2 pi / 10), a period of cos 10t [s]
  theta0_spread: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1]  # start = sim.theta0 + U(-s, s), inside the data's box [rad]
targets:
  fixed_fraction: 0.5    # half fixed points (odd episodes), half circles (even episodes) [-]
  box_fraction: 0.5      # target configurations in half the data's box sim.excitation.theta_range [-]
  sigma_min: 0.1         # sigma_min(J_g) above the 5th percentile of the training data's (0.097) [m/rad]
  distance: [0.05, 0.25]   # p_ref(0) from the start EE (case 1: 0.17, case 2: 0.12) [m]
  radius: [0.03, 0.08]   # circle radius (eq. 35: 0.071) [m]
  omega: 0.15707963267948966   # circle rate, eq. 35's pi / 20 [rad/s]
  max_tries: 1000        # rejection-sampling attempts per target [-]
ablation:                # other lifted models and readings on episodes 0 .. episodes-1 (half fixed, half circles)
  episodes: 100          # [-]
  controllers: [tfo_mpc, dk_mpc, dk_fosmc]   # each runs every model below: variant <controller>@<model>
  # ffsr/learn/registry.py: no lifting (Table 4's reference row), EDMDc, the DKN trained on the multi-step
  # objective (Table 4's second column), the state-dependent input matrix, the paper's DKN started at A = I, B = 0,
  # and the nominal robot's own input matrix at the measured state (the model-based upper reference);
  # controller.model is the paper's DKN with its input matrix identified (docs/learning.md)
  models: [linear, edmdc_poly2, dkn_d30_multistep, dkn_d40_bz, dkn_d30_identity, nominal_input]
  # the other readings of the baselines' gains, on controller.model (conf/readings/default.yaml):
  # '<controller>:<key>=<value>', variant <controller>[<key>=<value>]
  readings: ${readings.gains}
