# The tuning stage (docs/tuning.md): every controller gets the same budget of the same sampler over its own gains.
trials: 40               # per controller; trial 0 is the paper's gains [-]
draws: 32                # tuning draws per trial: 16 fixed points, 16 circles [-]
sampler: tpe             # tpe | random
sampler_seed: 0          # [-]
startup_trials: 10       # TPE's random trials first, the paper's among them [-]
workers: 1               # 1: trials one after another (the same study, the same bytes, on every run) [-]
storage: ""              # "": the journal file under out_dir/.cache/tuning/<key>/; or postgresql://... for a cluster
ranges: {}               # e.g. +tune.ranges.kp=[0.5,2.0]: a gain's range in place of its declared one
