# The satellite-capture scenario (docs/robustness.md): the EE reaches for a fixed point and, on the way, at
# `time`, grasps a payload at rest where it is (a solid sphere); from then on it holds the grasp point.
time: 0.5                # the grasp, mid-approach (the EE moves at ~0.1 m/s then) [s]
duration: 10.0           # [s]
masses: [1.0, 5.0, 20.0] # payloads, each run by every controller [kg]
radius: 0.15             # the payload sphere (inertia 2/5 m r^2 about its centre, on the EE point) [m]
kind: fixed              # the approach: fixed (a point, as case 1) | circle (as case 2, slow: ~8 mm/s)
episodes: 30             # draws of plant, start and approach per mass [-]
recovery_band: 0.01      # recovered: the EE error stays below this after the grasp [m]
batch: 10                # units (episode x mass) whose plants step in lockstep [-]
workers: 0               # processes; 0 = one per core [-]
shard: -1                # run only the units u with u % num_shards == shard; -1 = all, then merge [-]
num_shards: 1            # [-]
confidence: 0.95         # level of the bootstrap and Wilson intervals [-]
bootstrap_resamples: 1000   # [-]
record_episode: 0        # this episode of every controller and mass is recorded; -1 = none [-]
