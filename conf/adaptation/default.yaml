# What online self-learning buys (docs/adaptation.md): every controller of `methods` fixed and adaptive on
# the same draws (paired), in the capture scenario (capture.*) and on map cells around robustness.nominal.
methods: [tfo_mpc, dk_mpc]   # the MPCs: the controllers that run on the lifted model
adaptive: rls_model      # the adaptive arm's controller.adapt (chosen on episodes 100-119, docs/adaptation.md)
capture_episodes: 30     # per payload mass of capture.masses (1, 5, 20 kg) [-]
map_episodes: 30         # per map cell [-]
heavier: [1.5, 2.0]      # map cells: the nominal cell made this much heavier [-]
spread: [0.5]            # map cells: the nominal cell with +-50 % per body [-]
nominal_plant: true      # and the nominal plant itself: adaptation must not hurt there
speedup_target: 0.3      # "recovers at least 30 % faster" [-]
nominal_tolerance: 0.05  # "RMSE within 5 %" on the nominal plant [-]
batch: 10                # units stepped in lockstep [-]
workers: 0               # processes; 0 = one per core [-]
shard: -1                # run only the units u with u % num_shards == shard; -1 = all, then merge [-]
num_shards: 1            # [-]
confidence: 0.95         # [-]
bootstrap_resamples: 2000   # [-]
record_episode: 0        # recorded at the largest mass, fixed and adaptive (-1 = none) [-]
