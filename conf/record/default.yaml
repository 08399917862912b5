# Rerun recordings (.rrd) written by every run under out_dir/recordings/<stage>/.
enabled: true
trajectories: [0]        # which simulated trajectories get a recording [-]
every: 5                 # log the 3-D robot every ... control steps [-] (series are logged every step)
